#include "golden/golden_report.h"

#include "core/error.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace orbitrace {

namespace fs = std::filesystem;

namespace {

std::string fmt(const char* format, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, format, v);
    return buf;
}

size_t failed_cases(const GoldenRun& run) {
    size_t n = 0;
    for (const GoldenCaseResult& c : run.cases) n += !c.pass;
    return n;
}

// Written beside the target and renamed over it, so a CI never reads half a report.
void write_text_file(const fs::path& file, const std::string& text) {
    std::string name = ".";  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "." + s
    name += file.filename().string();
    name += ".tmp";
    const fs::path tmp = file.parent_path() / name;
    {
        std::ofstream out(tmp, std::ios::binary);
        out << text;
        out.close();
        if (!out) {
            std::error_code ec;
            fs::remove(tmp, ec);
            throw input_error(file.string(), "cannot write the report", "a writable file in an existing folder");
        }
    }
    std::error_code ec;
    fs::rename(tmp, file, ec);
    if (ec) throw input_error(file.string(), "cannot write the report", "a writable file", ec.message());
}

std::string failure_text(const GoldenCaseResult& c) {
    std::string out;
    for (const GoldenFrameResult& f : c.frames)
        if (!f.verdict.pass) out += (out.empty() ? "" : "; ") + ("frame " + std::to_string(f.frame) + ": " + f.verdict.failure);
    return out;
}

std::string relative_name(const fs::path& image, const fs::path& html_dir) {
    return image.empty() ? "" : image.lexically_relative(html_dir).generic_string();
}

}  // namespace

std::string describe_metric(const GoldenCase& c, const GoldenVerdict& v) {
    const GoldenThresholds& t = c.thresholds;
    std::string s = to_string(t.metric);  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "/" + s
    if (t.downsample > 1) {
        s += '/';
        s += std::to_string(t.downsample);
    }
    return s + " " + fmt("%.4g", v.value) + " (<= " + fmt("%.4g", t.threshold) + ")";
}

std::string describe_outliers(const GoldenCase& c, const GoldenVerdict& v) {
    const GoldenThresholds& t = c.thresholds;
    if (!t.check_outliers) return "outliers not checked";
    return "outliers " + fmt("%.3g", v.percent_over) + "% (<= " + fmt("%.3g", t.fail_percent) + "% over " +
           fmt("%.3g", t.pixel_threshold) + ")";
}

std::string xml_escape(const std::string& s, bool attribute) {
    std::string out;
    for (const char ch : s) {
        switch (ch) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&apos;"; break;
        case '\n': out += attribute ? "&#10;" : "\n"; break;  // a parser turns a raw newline in an
        case '\t': out += attribute ? "&#9;" : "\t"; break;   // attribute value into a space
        default:
            // XML 1.0 allows no other control characters, not even escaped.
            out += (unsigned char)ch < 0x20 ? '?' : ch;
        }
    }
    return out;
}

void write_golden_junit(const fs::path& file, const GoldenRun& run) {
    std::ostringstream x;
    const std::string suite = xml_escape(run.manifest.string());
    const std::string counts = "tests=\"" + std::to_string(run.cases.size()) + "\" failures=\"" +
                               std::to_string(failed_cases(run)) + "\" errors=\"0\" skipped=\"0\" time=\"" +
                               fmt("%.3f", run.seconds) + "\"";
    x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    x << "<testsuites name=\"orbitrace golden\" " << counts << ">\n";
    x << "  <testsuite name=\"" << suite << "\" " << counts << ">\n";
    for (const GoldenCaseResult& c : run.cases) {
        x << "    <testcase name=\"" << xml_escape(c.c->name) << "\" classname=\"golden\" file=\"" << suite
          << "\" time=\"" << fmt("%.3f", c.seconds) << "\">\n";
        std::string details;
        for (const GoldenFrameResult& f : c.frames)
            details += std::string(f.verdict.pass ? "PASS" : "FAIL") + " frame " + std::to_string(f.frame) + "  " +
                       describe_metric(*c.c, f.verdict) + "  " + describe_outliers(*c.c, f.verdict) +
                       (f.verdict.pass ? "" : "  " + f.verdict.failure) + "\n";
        details += "reproduce: " + c.command + "\n";
        if (!c.pass)
            x << "      <failure type=\"golden\" message=\"" << xml_escape(failure_text(c)) << "\">"
              << xml_escape(details, false) << "</failure>\n";
        x << "      <system-out>" << xml_escape(details, false) << "</system-out>\n";
        x << "    </testcase>\n";
    }
    x << "  </testsuite>\n</testsuites>\n";
    write_text_file(file, x.str());
}

namespace {

nlohmann::ordered_json run_json(const GoldenRun& run, const fs::path& image_dir) {
    using nlohmann::ordered_json;
    ordered_json cases = ordered_json::array();
    for (const GoldenCaseResult& c : run.cases) {
        const GoldenThresholds& t = c.c->thresholds;
        ordered_json frames = ordered_json::array();
        for (const GoldenFrameResult& f : c.frames) {
            const GoldenVerdict& v = f.verdict;
            // JSON has no infinity: a non-finite value is written as null.
            auto number = [](double d) { return std::isfinite(d) ? ordered_json(d) : ordered_json(nullptr); };
            ordered_json j = {{"frame", f.frame},
                              {"pass", v.pass},
                              {"failure", v.failure},
                              {"metric", to_string(t.metric)},
                              {"downsample", t.downsample},
                              {"value", number(v.value)},
                              {"threshold", t.threshold},
                              {"outliers_checked", t.check_outliers},
                              {"percent_over", number(v.percent_over)},
                              {"pixel_threshold", t.pixel_threshold},
                              {"fail_percent", t.fail_percent},
                              {"rmse", number(v.stats.rmse)},
                              {"max_error", number(v.stats.max_error)},
                              {"psnr_db", number(v.stats.psnr)},
                              {"flip", number(f.flip)},
                              {"seconds", f.seconds},
                              {"reference", f.reference.string()}};
            if (!f.images.expected_png.empty())
                j["images"] = {{"expected", relative_name(f.images.expected_png, image_dir)},
                               {"actual", relative_name(f.images.actual_png, image_dir)},
                               {"diff", relative_name(f.images.diff_png, image_dir)}};
            frames.push_back(std::move(j));
        }
        cases.push_back({{"name", c.c->name},
                         {"description", c.c->description},
                         {"pass", c.pass},
                         {"failure", failure_text(c)},
                         {"seconds", c.seconds},
                         {"command", c.command},
                         {"frames", std::move(frames)}});
    }
    return {{"manifest", run.manifest.string()},
            {"cases_total", run.cases.size()},
            {"cases_failed", failed_cases(run)},
            {"seconds", run.seconds},
            {"cases", std::move(cases)}};
}

}  // namespace

void write_golden_json(const fs::path& file, const GoldenRun& run) {
    write_text_file(file, run_json(run, file.parent_path()).dump(2) + "\n");
}

void write_golden_html(const fs::path& file, const GoldenRun& run) {
    const fs::path dir = file.parent_path();
    // The same five entities make text and attribute values safe in HTML.
    auto h = [](const std::string& text) { return xml_escape(text); };
    std::ostringstream o;
    const size_t failed = failed_cases(run);
    o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      << "<title>orbitrace golden: " << (failed ? std::to_string(failed) + " failed" : std::string("all passed"))
      << "</title>\n<style>\n"
      << "body{font-family:sans-serif;margin:16px;background:#f4f4f4;color:#222}\n"
      << "section{background:#fff;border-left:8px solid #2a2;margin:0 0 14px;padding:8px 12px}\n"
      << "section.fail{border-left-color:#d22}\n"
      << ".badge{display:inline-block;padding:1px 8px;color:#fff;background:#2a2;font-weight:bold}\n"
      << ".fail .badge{background:#d22}\n"
      << ".frame{display:flex;gap:10px;align-items:flex-start;margin:6px 0;flex-wrap:wrap}\n"
      << ".frame>div:first-child{width:280px}\n"
      << "figure{margin:0}figcaption{font-size:12px;text-align:center}\n"
      << "img{width:240px;image-rendering:pixelated;border:1px solid #888;display:block}\n"
      << "code{background:#eee;padding:2px 4px;font-size:12px}\n"
      << "</style>\n</head>\n<body>\n<h1>orbitrace golden check</h1>\n<p>" << h(run.manifest.string()) << ": "
      << run.cases.size() - failed << " of " << run.cases.size() << " cases passed in " << fmt("%.1f", run.seconds)
      << " s. Images: expected (the reference), actual (this run), both tone-mapped as <code>orbitrace preview</code>"
      << " at exposure 0, and the largest channel error in false colour (black: equal; yellow: 4 &times; the"
      << " pixel threshold or more).</p>\n";
    for (const GoldenCaseResult& c : run.cases) {
        o << "<section class=\"" << (c.pass ? "pass" : "fail") << "\">\n<h2><span class=\"badge\">"
          << (c.pass ? "PASS" : "FAIL") << "</span> " << h(c.c->name) << "</h2>\n";
        if (!c.c->description.empty()) o << "<p>" << h(c.c->description) << "</p>\n";
        o << "<p>Reproduce: <code>" << h(c.command) << "</code> (" << fmt("%.2f", c.seconds) << " s)</p>\n";
        for (const GoldenFrameResult& f : c.frames) {
            o << "<div class=\"frame\">\n<div><b>frame " << f.frame << "</b><br>" << h(describe_metric(*c.c, f.verdict))
              << "<br>" << h(describe_outliers(*c.c, f.verdict)) << "<br>PSNR " << fmt("%.2f", f.verdict.stats.psnr)
              << " dB, FLIP " << fmt("%.4f", f.flip) << "<br>" << (f.verdict.pass ? "pass" : "<b>" + h(f.verdict.failure) + "</b>") << "</div>\n";
            const std::pair<const char*, const fs::path*> images[] = {
                {"expected", &f.images.expected_png}, {"actual", &f.images.actual_png}, {"diff", &f.images.diff_png}};
            for (const auto& [label, path] : images)
                if (!path->empty())
                    o << "<figure><img src=\"" << h(relative_name(*path, dir)) << "\" alt=\"" << label
                      << "\"><figcaption>" << label << "</figcaption></figure>\n";
            o << "</div>\n";
        }
        o << "</section>\n";
    }
    o << "</body>\n</html>\n";
    write_text_file(file, o.str());
}

}  // namespace orbitrace
