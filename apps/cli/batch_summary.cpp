// A batch's summary: batch.json and batch.csv (one row per part) and
// index.html (a self-contained, sortable table with a thumbnail per part and
// links to each part's report); and the resolved manifest that Slurm tasks read.
#include "batch.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/artifacts.h"
#include "coverpath/version.h"

#include <cmath>
#include <fstream>
#include <sstream>

namespace coverpath::cli::batch {
namespace {

using nlohmann::json;

constexpr const char* kResolvedManifest = "batch-manifest.json";

std::string base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t a = static_cast<unsigned char>(bytes[i]);
    const std::uint32_t b = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0;
    const std::uint32_t c = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0;
    const std::uint32_t v = (a << 16) | (b << 8) | c;
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? table[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? table[v & 63] : '=';
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// A metric as text: empty for none, else fixed decimals.
std::string number_text(const json& v, int decimals) {
  if (!v.is_number()) return {};
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(decimals);
  out << v.get<double>();
  return out.str();
}

const json& metrics_of(const json& record) {
  static const json none = json::object();
  const auto it = record.find("metrics");
  return it != record.end() && it->is_object() ? *it : none;
}

json metric(const json& record, const char* key) {
  const json& m = metrics_of(record);
  return m.contains(key) ? m[key] : json(nullptr);
}

struct Column {
  const char* key;
  const char* title;
  int decimals;
};
const Column kMetricColumns[] = {
    {"coverage_pct", "coverage %", 1},         {"planned_coverage_pct", "planned %", 1},
    {"delivered_coverage_pct", "delivered %", 1}, {"unblowable_pct", "unblowable %", 1},
    {"viewpoints", "viewpoints", 0},           {"kept_viewpoints", "kept", 0},
    {"setups", "setups", 0},                   {"execution_s", "execution s", 1},
    {"plate_execution_s", "× copies s", 1}};

std::string index_html(const fs::path& out, const fs::path& input, const json& summary) {
  std::ostringstream h;
  const json& counts = summary["counts"];
  h << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>coverpath batch: "
    << html_escape(input.filename().string()) << "</title>\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<style>\n"
       "body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222}\n"
       "table{border-collapse:collapse}th,td{padding:4px 8px;border-bottom:1px solid #ddd;text-align:right;"
       "vertical-align:middle}\n"
       "th{cursor:pointer;background:#f3f5f8;position:sticky;top:0;user-select:none}th.text,td.text{text-align:left}\n"
       "th[aria-sort=ascending]::after{content:' \\25B2'}th[aria-sort=descending]::after{content:' \\25BC'}\n"
       "td.planned{color:#1b7a2e}td.refused{color:#9a6700}td.failed{color:#b42318;font-weight:600}\n"
       "td.reason{max-width:36em;text-align:left;font-size:12px;color:#555}img{display:block}\n"
       ".counts span{margin-right:1.2em}\n</style></head><body>\n"
    << "<h1>coverpath batch</h1>\n<p>" << html_escape(input.string()) << ": " << counts["parts"].get<int>()
    << " parts, planned by coverpath " << kVersion << ". Orange in a thumbnail: what the robot program does not "
    << "clean. Click a column to sort.</p>\n<p class=\"counts\" id=\"counts\"><span>planned <b>"
    << counts["planned"].get<int>() << "</b></span><span>refused <b>" << counts["refused"].get<int>()
    << "</b></span><span>failed <b>" << counts["failed"].get<int>() << "</b></span><span>copies on the plate <b>"
    << summary["plate"]["copies"].get<int>() << "</b></span><span>robot time for the plate <b>"
    << number_text(summary["plate"]["execution_s"], 0) << " s</b></span></p>\n";
  h << "<table id=\"parts\"><thead><tr><th class=\"text\" data-type=\"text\">part</th><th data-type=\"none\">"
       "view</th><th class=\"text\" data-type=\"text\">status</th><th data-type=\"number\">copies</th>";
  for (const Column& c : kMetricColumns) h << "<th data-type=\"number\">" << c.title << "</th>";
  h << "<th data-type=\"number\">planning s</th><th data-type=\"number\">peak MB</th>"
       "<th class=\"text\" data-type=\"text\">reason</th></tr></thead>\n<tbody>\n";
  for (const json& r : summary["parts"]) {
    const std::string name = r.value("name", std::string());
    const std::string status = r.value("status", std::string());
    h << "<tr><td class=\"text\" data-value=\"" << html_escape(name) << "\">";
    if (r["report"].is_string()) {
      h << "<a href=\"" << html_escape(r["report"].get<std::string>()) << "\">" << html_escape(name) << "</a>";
    } else {
      h << html_escape(name);
    }
    h << "<br><a class=\"log\" href=\"" << html_escape(r.value("log", name + "/plan.log")) << "\">log</a></td><td>";
    std::error_code ec;
    if (r["thumbnail"].is_string() && fs::is_regular_file(out / r["thumbnail"].get<std::string>(), ec)) {
      h << "<img width=\"96\" height=\"96\" alt=\"" << html_escape(name) << "\" src=\"data:image/png;base64,"
        << base64(read_file(out / r["thumbnail"].get<std::string>())) << "\">";
    }
    h << "</td><td class=\"text " << html_escape(status) << "\" data-value=\"" << html_escape(status) << "\">"
      << html_escape(status) << "</td><td data-value=\"" << r.value("copies", 1) << "\">" << r.value("copies", 1)
      << "</td>";
    for (const Column& c : kMetricColumns) {
      const json v = metric(r, c.key);
      h << "<td data-value=\"" << (v.is_number() ? number_text(v, 6) : "") << "\">" << number_text(v, c.decimals)
        << "</td>";
    }
    h << "<td data-value=\"" << number_text(r["planning_s"], 3) << "\">" << number_text(r["planning_s"], 1)
      << "</td><td data-value=\"" << number_text(r["peak_memory_mb"], 1) << "\">"
      << number_text(r["peak_memory_mb"], 0) << "</td><td class=\"reason\">"
      << html_escape(r.value("reason", std::string())) << "</td></tr>\n";
  }
  h << "</tbody></table>\n<script>\n"
       "(function(){const table=document.getElementById('parts');const body=table.tBodies[0];\n"
       "table.querySelectorAll('th').forEach((th,col)=>{const type=th.dataset.type;if(type==='none')return;\n"
       "th.addEventListener('click',()=>{const up=th.getAttribute('aria-sort')!=='ascending';\n"
       "table.querySelectorAll('th').forEach(o=>o.removeAttribute('aria-sort'));"
       "th.setAttribute('aria-sort',up?'ascending':'descending');\n"
       "const rows=Array.from(body.rows);const key=r=>{const c=r.cells[col];const v=c.dataset.value!==undefined?"
       "c.dataset.value:c.textContent;\n"
       "if(type==='number'){return v===''?null:Number(v);}return v.toLowerCase();};\n"
       "rows.sort((a,b)=>{const x=key(a),y=key(b);if(x===y)return 0;if(x===null)return 1;if(y===null)return -1;"
       "return (x<y?-1:1)*(up?1:-1);});\n"
       "rows.forEach(r=>body.appendChild(r));});});})();\n</script>\n</body></html>\n";
  return h.str();
}

json part_json(const Part& p) {
  return {{"name", p.name},
          {"path", p.path.string()},
          {"units", p.units},
          {"cell", p.cell.string()},
          {"copies", p.copies},
          {"options", p.options},
          {"origin", p.origin},
          {"bytes", p.bytes}};
}

}  // namespace

void write_summary(const fs::path& out, const fs::path& input, const std::vector<Part>& parts,
                   const std::vector<json>& records, double wall_s, int jobs) {
  json summary;
  summary["tool"] = "coverpath batch";
  summary["version"] = kVersion;
  summary["input"] = fs::absolute(input).lexically_normal().string();
  const StatusCounts statuses = count_statuses(records);
  int copies = 0;
  double plate_s = 0.0;
  for (const json& r : records) {
    copies += r.value("copies", 1);
    if (const json v = metric(r, "plate_execution_s"); v.is_number()) plate_s += v.get<double>();
  }
  summary["counts"] = {{"parts", parts.size()}, {"planned", statuses.planned}, {"refused", statuses.refused}, {"failed", statuses.failed}};
  summary["plate"] = {{"copies", copies}, {"execution_s", plate_s}};
  summary["parts"] = records;
  summary["run"] = {{"wall_s", wall_s}, {"jobs", jobs}};
  write_file_atomic(out / "batch.json", summary.dump(1) + "\n");

  std::ostringstream csv;
  csv << "name,status,reason,input,copies";
  for (const Column& c : kMetricColumns) csv << "," << c.key;
  csv << ",planning_s,peak_memory_mb\n";
  for (const json& r : records) {
    csv << csv_field(r.value("name", std::string())) << "," << r.value("status", std::string()) << ","
        << csv_field(r.value("reason", std::string())) << "," << csv_field(r.value("input", std::string())) << ","
        << r.value("copies", 1);
    for (const Column& c : kMetricColumns) csv << "," << number_text(metric(r, c.key), 6);
    csv << "," << number_text(r["planning_s"], 3) << "," << number_text(r["peak_memory_mb"], 1) << "\n";
  }
  write_file_atomic(out / "batch.csv", csv.str());
  write_file_atomic(out / "index.html", index_html(out, input, summary));
}

void write_resolved_manifest(const Resolved& resolved) {
  json j;
  j["tool"] = "coverpath batch";
  j["version"] = kVersion;
  j["input"] = fs::absolute(resolved.input).lexically_normal().string();
  const Settings& s = resolved.settings;
  j["settings"] = {{"threads_per_part", s.threads_per_part}, {"part_timeout_s", s.part_timeout_s},
                   {"part_memory_gb", s.part_memory_gb},     {"keep_failed", s.keep_failed},
                   {"thumbnails", s.thumbnails}};
  j["parts"] = json::array();
  for (const Part& p : resolved.parts) j["parts"].push_back(part_json(p));
  write_file_atomic(resolved.settings.out / kResolvedManifest, j.dump(1) + "\n");
}

Resolved read_resolved_manifest(const fs::path& out) {
  const fs::path file = out / kResolvedManifest;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw Error(ErrorKind::kBadManifest, file.string() +
                                             ": missing: this folder was not prepared by `coverpath batch --slurm`");
  }
  try {
    const json j = json::parse(read_file(file));
    if (j.value("tool", std::string()) != "coverpath batch") throw std::runtime_error("not a coverpath batch manifest");
    Resolved r;
    r.input = j.at("input").get<std::string>();
    const json& s = j.at("settings");
    r.settings.out = out;
    r.settings.threads_per_part = s.at("threads_per_part").get<int>();
    r.settings.part_timeout_s = s.at("part_timeout_s").get<double>();
    r.settings.part_memory_gb = s.at("part_memory_gb").get<double>();
    r.settings.keep_failed = s.at("keep_failed").get<bool>();
    r.settings.thumbnails = s.at("thumbnails").get<bool>();
    for (const json& p : j.at("parts")) {
      Part part;
      part.name = p.at("name").get<std::string>();
      part.path = p.at("path").get<std::string>();
      part.units = p.at("units").get<std::string>();
      part.cell = p.at("cell").get<std::string>();
      part.copies = p.at("copies").get<int>();
      part.options = p.at("options").get<std::vector<std::string>>();
      part.origin = p.at("origin").get<std::string>();
      part.bytes = p.at("bytes").get<std::uintmax_t>();
      r.parts.push_back(std::move(part));
    }
    return r;
  } catch (const std::exception& e) {
    throw Error(ErrorKind::kBadManifest, file.string() + ": " + e.what() + "; prepare it again with --slurm");
  }
}

}  // namespace coverpath::cli::batch
