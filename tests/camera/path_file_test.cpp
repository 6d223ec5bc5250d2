// Camera-path JSON files: what valid files mean, and the exact message for each kind of bad file.
#include "test_util.h"

#include "camera/camera_path.h"
#include "core/error.h"

namespace orbitrace {
namespace {

std::string error_of(const std::string& text) {
    try {
        parse_camera_path(text, "blog.json");
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

const std::string kHead = R"({"frames": 10, "fps": 24, )";
const std::string kCamera = R"("camera": {"position": [0,0,3], "look_at": [0,0,0]})";

std::string with_moves(const std::string& moves) {
    return kHead + kCamera + R"(, "moves": [)" + moves + "]}";
}
std::string with_camera(const std::string& camera) {
    return kHead + R"("camera": {)" + camera + "}}";
}
const std::string kKey = R"({"frame": 0, "position": [0,0,3], "look_at": [0,0,0]})";

TEST(PathFile, ParsesMovesAndCameraFields) {
    const CameraPath path = parse_camera_path(
        R"({"description": "x", "frames": 12, "fps": 30,
            "camera": {"position": [1,2,3], "orientation_xyzw": [0, 0.70710678, 0, 0.70710678],
                       "yfov_deg": 50},
            "moves": [{"type": "spin", "axis": [0,2,0], "deg_per_frame": 90, "frame": "local"}]})",
        "ok.json");
    EXPECT_EQ(path.frame_count(), 12);
    EXPECT_EQ(path.fps(), 30.0);
    ASSERT_TRUE(path.yfov_rad());
    EXPECT_NEAR(*path.yfov_rad(), radians(50), 1e-15);
    EXPECT_FALSE(path.is_keyframed());
    // [x,y,z,w] = 90° about +Y: the camera looks down -X, and a local 90° spin turns it to +Z.
    EXPECT_NEAR(glm::length(path.pose_at(0).orientation), 1.0, 1e-15);
    EXPECT_VEC_NEAR(path.pose_at(0).forward(), dvec3(-1, 0, 0), 1e-8);
    EXPECT_VEC_NEAR(path.pose_at(1).forward(), dvec3(0, 0, 1), 1e-8);
    EXPECT_VEC_NEAR(path.pose_at(5).position, dvec3(1, 2, 3), 0.0);
}

TEST(PathFile, ParsesKeyframesWithDefaults) {
    const CameraPath path = parse_camera_path(
        R"({"frames": 10, "fps": 24, "yfov_deg": 30,
            "keyframes": [{"frame": 0, "position": [0,0,3], "look_at": [0,0,0]},
                          {"frame": 4.5, "position": [3,0,0], "look_at": [0,0,0], "up": [0,1,0]}]})",
        "keys.json");
    EXPECT_TRUE(path.is_keyframed());
    EXPECT_VEC_NEAR(path.pose_at(2.25).position, dvec3(1.5, 0, 1.5), 1e-15);  // linear default
    EXPECT_VEC_NEAR(path.pose_at(2.25).forward(), glm::normalize(dvec3(-1, 0, -1)),
                    1e-12);                                        // slerp
    EXPECT_VEC_NEAR(path.pose_at(0).up(), dvec3(0, 1, 0), 1e-15);  // up defaults to +Y
}

TEST(PathFile, MalformedJsonGivesLineAndColumn) {
    EXPECT_EQ(
        error_of("{\n  \"frames\": 10,\n  \"fps\": 24,\n  \"camera\": {\"position\": [0,0,3],}\n}"),
        "blog.json:4:34: malformed JSON: syntax error while parsing object key - unexpected '}'; "
        "expected string literal");
    EXPECT_EQ(error_of(""),
              "blog.json:1:1: malformed JSON: syntax error while parsing value - "
              "unexpected end of input; expected '[', '{', or a literal");
    EXPECT_EQ(error_of("[1,2]"), "blog.json: wrong type; expected a JSON object, found [1,2]");
}

// make_nested_json.py's reproducer (issue 21): 80,000 nested arrays overflowed the stack. The
// depth is checked on the raw text, before nlohmann parses it, and strings do not count.
TEST(PathFile, DeepNestingIsRefusedBeforeParsing) {
    const size_t depth = 80000;
    EXPECT_EQ(error_of(R"({"frames": )" + std::string(depth, '[') + std::string(depth, ']') + R"(, "fps": 24})"),
              "blog.json:1:523: JSON nested deeper than 512 levels; expected at most 512 nested arrays "
              "and objects, found more at byte 522");
    std::string ok = R"({"description": ")" + std::string(1000, '[') + R"(\"{", "frames": )";
    for (int i = 0; i < 510; ++i) ok += "[";
    ok += "1";
    for (int i = 0; i < 510; ++i) ok += "]";
    EXPECT_EQ(error_of(ok + ", \"fps\": 24}"), "blog.json:/frames: wrong type; expected a positive integer, found [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[...");
}

TEST(PathFile, NonFiniteNumbers) {
    EXPECT_EQ(error_of(with_camera(R"("position": [0,0,3], "look_at": [0,0,1e999])")),
              "blog.json:1:75: number out of range; expected a finite number, found 1e999");
    EXPECT_EQ(
        error_of(with_moves(
            R"({"type": "orbit", "pivot": [0,0,0], "axis": [0,1,0], "deg_per_frame": null})")),
        "blog.json:/moves/0/deg_per_frame: wrong type; expected a finite number, found null");
}

// "pivot": "bounds_center" and "distance": "fit" place a path on a scene: points move with the
// bounds' centre, lengths scale so the initial camera sits at the fitting distance.
TEST(PathFile, SceneRelativePathsArePlacedOnTheBounds) {
    const std::string text = R"({"frames": 10, "fps": 24, "pivot": "bounds_center", "distance": "fit", )"
                             R"("camera": {"position": [0,0,3], "look_at": [0,0,0], "yfov_deg": 40}, )"
                             R"("moves": [{"type": "orbit", "pivot": [-0.5,0,0], "axis": [0,1,0], "deg_per_frame": 3}]})";
    const CameraPath as_is = parse_camera_path(text, "blog.json");
    EXPECT_TRUE(as_is.scene_relative());
    EXPECT_NEAR(glm::distance(as_is.pose_at(0).position, dvec3(0, 0, 3)), 0.0, 1e-12);
    PathPlacement placement;
    placement.centre = dvec3(10, -2, 5);
    placement.radius = 0.25;
    const CameraPath placed = parse_camera_path(text, "blog.json", &placement);
    const double s = fit_distance(0.25, radians(40.0), 4.0 / 3.0) / 3.0;
    EXPECT_NEAR(glm::distance(placed.pose_at(0).position, placement.centre + dvec3(0, 0, 3 * s)), 0.0, 1e-9);
    // The orbit turns about the placed pivot: the camera's distance to it is kept.
    const dvec3 pivot = placement.centre + dvec3(-0.5 * s, 0, 0);
    for (double f : {0.0, 3.0, 7.5})
        EXPECT_NEAR(glm::distance(placed.pose_at(f).position, pivot), glm::distance(placed.pose_at(0).position, pivot), 1e-9);
    // The orientation is the file's: looking at the centre at frame 0.
    EXPECT_NEAR(glm::dot(placed.pose_at(0).forward(), dvec3(0, 0, -1)), 1.0, 1e-12);
    EXPECT_EQ(error_of(R"({"frames": 1, "fps": 24, "pivot": "origin", )" + kCamera + "}"),
              "blog.json:/pivot: unknown value; expected one of bounds_center, found \"origin\"");
    EXPECT_THROW(parse_camera_path(R"({"frames": 1, "fps": 24, "distance": "fit", "camera": {"position": [0,0,0], "orientation_xyzw": [0,0,0,1]}})",
                                   "blog.json", &placement),
                 InputError);
}

TEST(PathFile, UnknownAndDuplicateKeys) {
    EXPECT_EQ(error_of(kHead + R"("colour": 1, )" + kCamera + "}"),
              "blog.json:/colour: unknown key; expected one of description, frames, fps, yfov_deg, "
              "camera, moves, pivot, distance, found \"colour\"");
    EXPECT_EQ(
        error_of(with_moves(
            R"({"type": "orbit", "pivot": [0,0,0], "axis": [0,1,0], "deg_per_frame": 3, "axis": [1,0,0]})")),
        "blog.json:/moves/0/axis: duplicate key; expected each key once, found \"axis\" twice");
    EXPECT_EQ(
        error_of(with_moves(
            R"({"type": "spin", "axis": [0,1,0], "deg_per_frame": 3, "frame": "world", "pivot": [0,0,0]})")),
        "blog.json:/moves/0/pivot: unknown key; expected one of type, axis, deg_per_frame, frame, "
        "found \"pivot\"");
    EXPECT_EQ(
        error_of(kHead + R"("keyframes": [], )" + kCamera + "}"),
        "blog.json:/camera: \"camera\" cannot be combined with \"keyframes\"; expected either "
        "camera and moves, or keyframes");
}

TEST(PathFile, WrongTypesAndValues) {
    EXPECT_EQ(error_of(with_moves(
                  R"({"type": "orbit", "pivot": [0,0,0], "axis": [0,1,0], "deg_per_frame": 3},
                                     {"type": "spin", "axis": "y", "deg_per_frame": 3, "frame": "world"})")),
              "blog.json:/moves/1/axis: wrong type; expected an array of 3 numbers, found \"y\"");
    EXPECT_EQ(
        error_of(with_moves(
            R"({"type": "spin", "axis": [0,1,0], "deg_per_frame": 3, "frame": "camera"})")),
        "blog.json:/moves/0/frame: unknown value; expected one of local, world, found \"camera\"");
    EXPECT_EQ(
        error_of(with_moves(R"({"type": "zoom"})")),
        "blog.json:/moves/0/type: unknown value; expected one of orbit, spin, found \"zoom\"");
    EXPECT_EQ(error_of(with_moves(R"({"type": "orbit", "pivot": [0,0,0], "axis": [0,1,0]})")),
              "blog.json:/moves/0: missing key \"deg_per_frame\"; expected a number");
    EXPECT_EQ(error_of(kHead + kCamera + R"(, "moves": {}})"),
              "blog.json:/moves: wrong type; expected an array of moves, found {}");
    EXPECT_EQ(error_of(kHead + R"("description": 3, )" + kCamera + "}"),
              "blog.json:/description: wrong type; expected a string, found 3");
    EXPECT_EQ(
        error_of(R"({"frames": 10, "fps": 24, "keyframes": [)" + kKey +
                 R"(], "orientation_interpolation": "cubic"})"),
        "blog.json:/orientation_interpolation: unknown value; expected one of step, slerp, squad, "
        "found \"cubic\"");
}

TEST(PathFile, ZeroLengthAxes) {
    EXPECT_EQ(error_of(with_moves(
                  R"({"type": "spin", "axis": [0,0,0], "deg_per_frame": 3, "frame": "world"})")),
              "blog.json:/moves/0/axis: zero-length vector; expected a non-zero direction, found "
              "[0,0,0]");
    EXPECT_EQ(
        error_of(with_camera(R"("position": [0,0,3], "look_at": [0,0,0], "up": [0,0,0])")),
        "blog.json:/camera/up: zero-length vector; expected a non-zero direction, found [0,0,0]");
}

TEST(PathFile, Quaternions) {
    EXPECT_EQ(error_of(with_camera(R"("position": [0,0,3], "orientation_xyzw": [0,0,0,1.1])")),
              "blog.json:/camera/orientation_xyzw: quaternion is not unit length; expected a norm "
              "within 0.001 of 1, found norm 1.1");
    EXPECT_EQ(error_of(with_camera(R"("position": [0,0,3], "orientation_xyzw": [0,0,1])")),
              "blog.json:/camera/orientation_xyzw: wrong type; expected an array of 4 numbers "
              "[x, y, z, w], found [0,0,1]");
    // Within tolerance: accepted and normalised.
    EXPECT_EQ(error_of(with_camera(R"("position": [0,0,3], "orientation_xyzw": [0,0,0,1.0009])")),
              "no error");
}

TEST(PathFile, FrameCountsAndRates) {
    EXPECT_EQ(error_of(R"({"frames": 0, "fps": 24, )" + kCamera + "}"),
              "blog.json:/frames: frame count must be positive; expected an integer >= 1, found 0");
    EXPECT_EQ(
        error_of(R"({"frames": -3, "fps": 24, )" + kCamera + "}"),
        "blog.json:/frames: frame count must be positive; expected an integer >= 1, found -3");
    EXPECT_EQ(error_of(R"({"frames": 2.5, "fps": 24, )" + kCamera + "}"),
              "blog.json:/frames: wrong type; expected a positive integer, found 2.5");
    EXPECT_EQ(error_of(R"({"frames": 4000000000, "fps": 24, )" + kCamera + "}"),
              "blog.json:/frames: frame count too large; expected at most 2^24 (16777216), found 4000000000");
    EXPECT_EQ(error_of(R"({"frames": 10, "fps": 0, )" + kCamera + "}"),
              "blog.json:/fps: fps must be positive; expected a positive number, found 0");
    EXPECT_EQ(error_of(R"({"fps": 24, )" + kCamera + "}"),
              "blog.json: missing key \"frames\"; expected a positive integer");
    EXPECT_EQ(error_of(R"({"frames": 10, "fps": 24, "yfov_deg": 180, )" + kCamera + "}"),
              "blog.json:/yfov_deg: field of view out of range; expected a number of degrees in "
              "(0, 180), "
              "found 180");
    EXPECT_EQ(error_of(R"({"frames": 10, "fps": 24, "yfov_deg": 40,
                           "camera": {"position": [0,0,3], "look_at": [0,0,0], "yfov_deg": 50}})"),
              "blog.json:/camera/yfov_deg: yfov_deg given twice; expected it either at the top "
              "level or in camera");
}

TEST(PathFile, KeyframeOrder) {
    const std::string key5 = R"({"frame": 5, "position": [0,0,3], "look_at": [0,0,0]})";
    EXPECT_EQ(error_of(R"({"frames": 10, "fps": 24, "keyframes": [)" + kKey + "," + key5 + "," +
                       key5 + "]}"),
              "blog.json:/keyframes/2/frame: keyframe frames must strictly increase; expected a "
              "frame > 5, found 5");
    EXPECT_EQ(error_of(R"({"frames": 10, "fps": 24, "keyframes": [)" + key5 + "," + kKey + "]}"),
              "blog.json:/keyframes/1/frame: keyframe frames must strictly increase; expected a "
              "frame > 5, found 0");
    EXPECT_EQ(error_of(R"({"frames": 10, "fps": 24, "keyframes": []})"),
              "blog.json:/keyframes: no keyframes; expected at least one keyframe, found []");
}

TEST(PathFile, OrientationSpecification) {
    EXPECT_EQ(error_of(with_camera(R"("position": [0,0,3], "look_at": [0,0,3])")),
              "blog.json:/camera/look_at: look_at equals position; expected a point other than the "
              "camera position, found [0,0,3]");
    EXPECT_EQ(
        error_of(with_camera(
            R"("position": [0,0,3], "look_at": [0,0,0], "orientation_xyzw": [0,0,0,1])")),
        "blog.json:/camera: both look_at and orientation_xyzw given; expected exactly one of them");
    EXPECT_EQ(
        error_of(with_camera(R"("position": [0,0,3])")),
        "blog.json:/camera: missing orientation; expected \"look_at\" (with optional \"up\") or "
        "\"orientation_xyzw\"");
    EXPECT_EQ(error_of(with_camera(
                  R"("position": [0,0,3], "orientation_xyzw": [0,0,0,1], "up": [0,1,0])")),
              "blog.json:/camera/up: up is only used with look_at; expected no up next to "
              "orientation_xyzw");
}

TEST(PathFile, MissingFileIsNamed) {
    try {
        load_camera_path("/nonexistent/blog.json");
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_STREQ(
            e.what(),
            "/nonexistent/blog.json: cannot open camera path file; expected a readable JSON file");
    }
}

}  // namespace
}  // namespace orbitrace
