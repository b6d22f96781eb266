#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/report/report_page.h"

namespace semfield {

extern const char kViewerScript[];  // web/viewer.js bundled with three.js (viewer_script.cpp)

namespace report_detail {
namespace {

namespace fs = std::filesystem;

std::string Base64(const void* data, std::size_t size) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* bytes = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const unsigned v =
        bytes[i] << 16 | (i + 1 < size ? bytes[i + 1] << 8 : 0) | (i + 2 < size ? bytes[i + 2] : 0);
    out += kAlphabet[v >> 18 & 63];
    out += kAlphabet[v >> 12 & 63];
    out += i + 1 < size ? kAlphabet[v >> 6 & 63] : '=';
    out += i + 2 < size ? kAlphabet[v & 63] : '=';
  }
  return out;
}

std::string Escape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string FileBase64(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowFileError(path, "cannot open");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  const std::string s = bytes.str();
  return Base64(s.data(), s.size());
}

// A number from a metrics object, formatted, or "–".
std::string Number(const nlohmann::json& object, const char* key, const char* format) {
  if (!object.is_object() || !object.contains(key) || !object[key].is_number()) return "–";
  return fmt::format(fmt::runtime(format), object[key].get<double>());
}

std::string MetricsTable(const nlohmann::json& metrics) {
  std::string html =
      "<table><tr><th></th><th>Chamfer (µm)</th><th>accuracy (µm)</th><th>completeness "
      "(µm)</th><th>F-score</th><th>normal error, mean / median (°)</th><th>E<sub>BSE</sub></th>"
      "<th>S<sub>shadow</sub></th></tr>\n";
  auto row = [&](const std::string& name, const nlohmann::json& r, const nlohmann::json& m) {
    html += fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / {}</td><td>{}</td>"
        "<td>{}</td></tr>\n",
        Escape(name), Number(r, "chamfer", "{:.4f}"), Number(r, "accuracy", "{:.4f}"),
        Number(r, "completeness", "{:.4f}"), Number(r, "fscore", "{:.3f}"),
        Number(r, "normal_error_mean_deg", "{:.2f}"),
        Number(r, "normal_error_median_deg", "{:.2f}"), Number(m, "E_BSE", "{:.4f}"),
        Number(m, "S_shadow", "{:.2f}"));
  };
  for (const nlohmann::json& entry : metrics) {
    const nlohmann::json& m = entry["metrics"];
    const std::string name = entry["name"].get<std::string>();
    row(name, m.contains("reconstruction") ? m["reconstruction"] : nlohmann::json(), m);
    // The part the views support (docs/outputs.md), as `semfield eval` scored it.
    const nlohmann::json support = m.value("support", nlohmann::json());
    if (!support.is_object() || !support.value("supported", nlohmann::json()).is_object()) continue;
    const double supported = support.value("supported_area_um2", 0.0),
                 area = supported + support.value("unsupported_area_um2", 0.0);
    row(fmt::format("{}: the part the views support ({:.0f} % of the area)", name,
                    area > 0 ? 100 * supported / area : 0.0),
        support["supported"], nlohmann::json());
  }
  return html + "</table>\n";
}

std::string DetectorTable(const nlohmann::json& detector) {
  if (detector.is_null()) return "";
  std::string html =
      "<table><tr><th>segment</th><th>azimuth (°)</th><th>c</th><th>d</th><th>e</th>";
  const bool truth = !detector["truth"].is_null();
  if (truth) html += "<th>c̄</th><th>d̄</th><th>ē</th>";
  html += "</tr>\n";
  const nlohmann::json& l = detector["learned"];
  for (std::size_t i = 0; i < l["c"].size(); ++i) {
    html +=
        fmt::format("<tr><td>Q{}</td><td>{:.1f}</td><td>{:.4f}</td><td>{:.4f}</td><td>{:.4f}</td>",
                    i + 1, detector["segment_azimuths_deg"][i].get<double>(),
                    l["c"][i].get<double>(), l["d"][i].get<double>(), l["e"][i].get<double>());
    if (truth) {
      const nlohmann::json& t = detector["truth"];
      html += i < t["c"].size() ? fmt::format("<td>{:.4f}</td><td>{:.4f}</td><td>{:.4f}</td>",
                                              t["c"][i].get<double>(), t["d"][i].get<double>(),
                                              t["e"][i].get<double>())
                                : "<td></td><td></td><td></td>";
    }
    html += "</tr>\n";
  }
  html += "</table>\n<p>g(θ) = 1 + p₁θ + p₂θ² + p₃θ³ + p₄θ⁴ with p = (";
  for (std::size_t k = 0; k < l["p"].size(); ++k)
    html += fmt::format("{}{:.4f}", k ? ", " : "", l["p"][k].get<double>());
  html += ")";
  if (truth) {
    html += "; the truth's p̄ = (";
    for (std::size_t k = 0; k < detector["truth"]["p"].size(); ++k)
      html += fmt::format("{}{:.4f}", k ? ", " : "", detector["truth"]["p"][k].get<double>());
    html += ")";
  }
  return html + " (SPEC §6).</p>\n";
}

std::string RunTable(const nlohmann::json& run) {
  if (!run.is_object()) return "<p>No run.json (the run did not finish, or predates it).</p>\n";
  const nlohmann::json seconds = run.value("seconds", nlohmann::json::object());
  const nlohmann::json mesh = run.value("mesh", nlohmann::json::object());
  auto number = [](const nlohmann::json& j, const char* key, const char* format) {
    return j.contains(key) && j[key].is_number()
               ? fmt::format(fmt::runtime(format), j[key].get<double>())
               : std::string("–");
  };
  const std::string resumed = run.contains("start_step") && run["start_step"].is_number() &&
                                      run["start_step"].get<int>() > 0
                                  ? fmt::format(" (resumed at {})", run["start_step"].get<int>())
                                  : "";
  std::string diverging;
  if (const nlohmann::json d = run.value("depth_loss", nlohmann::json());
      d.is_object() && d.value("diverging", false))
    diverging = fmt::format(
        "<p class=\"notes\">Diverging: the depth loss went from {:.4g} at step {} (the BSE term "
        "settled in) to {:.4g} at step {}, while the BSE loss went from {:.4g} to {:.4g}. The BSE "
        "term pulled the surface off the coarse depth: the mesh may be an envelope around the "
        "specimen.</p>\n",
        d.value("settled", 0.0), d.value("settled_step", 0), d.value("now", 0.0),
        d.value("step", 0), d.value("bse_entered", 0.0), d.value("bse_now", 0.0));
  return diverging +
         fmt::format(
             "<table><tr><th>steps</th><th>samples per "
             "second</th><th>training</th><th>extraction</th>"
             "<th>view maps</th><th>total</th><th>triangles</th></tr>\n"
             "<tr><td>{}{}</td><td>{}</td><td>{} s</td><td>{} s</td><td>{} s</td><td>{} s</td>"
             "<td>{}</td></tr></table>\n",
             number(run, "steps", "{:.0f}"), resumed, number(run, "samples_per_second", "{:.3g}"),
             number(seconds, "training", "{:.0f}"), number(seconds, "extraction", "{:.0f}"),
             number(seconds, "view_maps", "{:.0f}"), number(seconds, "total", "{:.0f}"),
             number(mesh, "triangles", "{:.0f}"));
}

constexpr char kStyle[] = R"(
body { font-family: system-ui, sans-serif; margin: 0 auto; max-width: 1100px; padding: 1em 2em;
       color: #222; background: #fff; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 2em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
td, th { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
td:first-child, th:first-child { text-align: left; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; }
#viewer { width: 100%; border: 1px solid #ddd; } #viewer canvas { display: block; }
pre { background: #f6f6f6; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
.notes { color: #a33; } button { margin: 0.3em 0.3em 0.3em 0; }
)";

}  // namespace

void WriteReportPage(const fs::path& path, const PageContent& content) {
  const fs::path folder = path.parent_path();
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<title>" + Escape(content.title) + "</title>\n<style>" + kStyle +
          "</style>\n</head>\n<body>\n";
  html += "<h1>" + Escape(content.title) + "</h1>\n";
  const nlohmann::json& d = content.dataset;
  html += fmt::format(
      "<p>Dataset <code>{}</code>: {} views of {}×{} px, {} projection, {} detector{}.</p>\n",
      Escape(d["path"].get<std::string>()), d["views"].get<std::size_t>(),
      d["size_px"][0].get<int>(), d["size_px"][1].get<int>(), d["projection"].get<std::string>(),
      d["detector"].get<std::string>(),
      !d["um_per_unit"].is_null()
          ? fmt::format(", {:.4g} µm per scene unit", d["um_per_unit"].get<double>())
      : d.value("length_unit", "") == "px"
          ? ", lengths in pixels of the images (px): the pixel size is unknown"
          : ", units unknown (no um_per_unit)");

  std::vector<float> positions;
  for (const Eigen::Vector3d& v : content.viewer_mesh.vertices)
    for (int k = 0; k < 3; ++k) positions.push_back(static_cast<float>(v[k]));
  std::vector<std::uint32_t> indices;
  for (const Eigen::Vector3i& t : content.viewer_mesh.triangles)
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<std::uint32_t>(t[k]));
  Eigen::AlignedBox3d bounds;
  for (const Eigen::Vector3d& v : content.viewer_mesh.vertices) bounds.extend(v);
  const Eigen::Vector3d size =
      bounds.isEmpty() ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : Eigen::Vector3d(bounds.sizes());
  html += "<h2>The surface in 3D</h2>\n";
  html += fmt::format(
      "<p>Drag to turn, scroll to zoom, right-drag to pan. {} triangles (mesh.ply coarsened for "
      "display); the box spans {:.3g} × {:.3g} × {:.3g} {}.</p>\n",
      content.viewer_mesh.triangles.size(), size.x(), size.y(), size.z(), content.viewer_unit);
  html +=
      "<div><button id=\"view-oblique\">oblique</button><button id=\"view-top\">top</button>"
      "<button id=\"view-wireframe\">wireframe</button></div>\n<div id=\"viewer\"></div>\n";
  html += "<script id=\"semfield-mesh\" type=\"application/json\">{\"unit\":\"" +
          content.viewer_unit + "\",\"positions\":\"" +
          Base64(positions.data(), positions.size() * sizeof(float)) + "\",\"indices\":\"" +
          Base64(indices.data(), indices.size() * sizeof(std::uint32_t)) + "\"}</script>\n";

  if (!content.metrics.empty()) {
    html += "<h2>Accuracy against the simulation's truth</h2>\n" + MetricsTable(content.metrics);
    html +=
        "<p>SPEC §10: Chamfer distance, F-score at the threshold in metrics.json, the angle "
        "between matched normals, the detector model's error E<sub>BSE</sub> and the shadow "
        "maps' score S<sub>shadow</sub>; from <code>semfield eval</code>.</p>\n";
  }
  for (const Figure& f : content.figures) {
    html += "<h2>" + Escape(f.title) + "</h2>\n<figure><img alt=\"" + Escape(f.title) +
            "\" src=\"data:image/png;base64," + FileBase64(f.file) + "\"><figcaption>" +
            Escape(f.caption) + " <a href=\"" + f.file.filename().string() + "\">" +
            f.file.filename().string() + "</a></figcaption></figure>\n";
    if (f.file.filename() == "bse_model.png") html += DetectorTable(content.detector);
  }
  html += "<h2>The run</h2>\n" + RunTable(content.run);
  if (!content.notes.empty()) {
    html += "<ul class=\"notes\">\n";
    for (const std::string& note : content.notes) html += "<li>" + Escape(note) + "</li>\n";
    html += "</ul>\n";
  }
  if (!content.settings.empty())
    html += "<h2>Settings (config.yaml)</h2>\n<pre>" + Escape(content.settings) + "</pre>\n";
  html += "<script>\n";
  html += kViewerScript;
  html += "\n</script>\n</body>\n</html>\n";
  WriteTextAtomically(path, html);
}

}  // namespace report_detail
}  // namespace semfield
