#include "heft/io/model_export.hpp"

#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "heft/core/number_text.hpp"
#include "heft/inertia/converters.hpp"
#include "heft/io/xml_scan.hpp"

namespace heft {
namespace {

void CheckName(const std::string& what, const std::string& name) {
  if (name.empty() || name.find_first_of("<>&\"'") != std::string::npos) {
    throw std::invalid_argument(what + " '" + name + "' is empty or holds one of < > & \" ' (not an XML attribute value)");
  }
}

void CheckPayload(const ExportPayload& p, const char* what) {
  if (!(p.mass > 0.0) || !std::isfinite(p.mass)) {
    throw std::domain_error(std::string(what) + ": the mass is not positive (" + RoundTripText(p.mass) + " kg)");
  }
}

std::string UrdfInertialElement(const ExportPayload& p, const std::string& indent) {
  return ToUrdfXml(ToUrdf(p.mass, p.com, p.inertia_com), indent);
}

/// One XML tag of a text: [begin, end) spans "<…>".
struct Tag {
  std::size_t begin = 0, end = 0;
  std::string element;     ///< "body", "worldbody", …; empty for a closing tag
  bool closing = false;    ///< "</…>"
  bool self_closing = false;
  std::string name_attribute;  ///< the value of name="…", if any
};

/// Every element tag of `text` in order, skipping comments, processing instructions, CDATA and
/// declarations. @throws std::invalid_argument for a tag that does not end.
std::vector<Tag> Tags(const std::string& text, const std::string& source) {
  std::vector<Tag> tags;
  std::size_t i = 0;
  const auto skip_to = [&](std::size_t from, std::string_view end_mark) {
    const std::size_t e = text.find(end_mark, from);
    if (e == std::string::npos) throw std::invalid_argument(source + ": an unterminated '" + std::string(end_mark) + "' section");
    return e + end_mark.size();
  };
  while ((i = text.find('<', i)) != std::string::npos) {
    if (const auto section = XmlSkippedSectionAt(text, i)) {
      i = skip_to(section->body, section->end_mark);
      continue;
    }
    Tag tag;
    tag.begin = i;
    const std::size_t k = XmlTagEnd(text, i);
    if (k >= text.size()) throw std::invalid_argument(source + ": a tag at byte " + std::to_string(i + 1) + " does not end");
    tag.end = k + 1;
    const std::string_view body(text.data() + i + 1, k - i - 1);
    tag.closing = !body.empty() && body.front() == '/';
    tag.self_closing = !body.empty() && body.back() == '/';
    std::size_t n = tag.closing ? 1 : 0;
    std::size_t m = n;
    while (m < body.size() && body[m] != ' ' && body[m] != '\t' && body[m] != '\n' && body[m] != '\r' && body[m] != '/') ++m;
    tag.element = std::string(body.substr(n, m - n));
    // name="…" or name='…' (an attribute boundary before it)
    for (std::size_t a = m; a < body.size();) {
      const std::size_t at = body.find("name", a);
      if (at == std::string_view::npos) break;
      const bool boundary = at > 0 && (body[at - 1] == ' ' || body[at - 1] == '\t' || body[at - 1] == '\n' || body[at - 1] == '\r');
      std::size_t e = at + 4;
      while (e < body.size() && (body[e] == ' ' || body[e] == '\t')) ++e;
      if (boundary && e < body.size() && body[e] == '=') {
        ++e;
        while (e < body.size() && (body[e] == ' ' || body[e] == '\t')) ++e;
        if (e < body.size() && (body[e] == '"' || body[e] == '\'')) {
          const std::size_t close = body.find(body[e], e + 1);
          if (close != std::string_view::npos) {
            tag.name_attribute = std::string(body.substr(e + 1, close - e - 1));
            break;
          }
        }
      }
      a = at + 4;
    }
    tags.push_back(std::move(tag));
    i = k + 1;
  }
  return tags;
}

}  // namespace

std::string ExportUrdfLink(const ExportPayload& p, const ModelPlacement& where) {
  CheckPayload(p, "urdf export");
  CheckName("the link name", where.name);
  CheckName("the parent link", where.parent);
  return "<!-- heft export: " + p.frame + " -->\n<link name=\"" + where.name + "\">\n" + UrdfInertialElement(p, "  ") +
         "</link>\n<joint name=\"" + where.name + "_joint\" type=\"fixed\">\n  <parent link=\"" + where.parent +
         "\"/>\n  <child link=\"" + where.name + "\"/>\n  <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n</joint>\n";
}

std::string ExportMujocoBody(const ExportPayload& p, const ModelPlacement& where) {
  CheckPayload(p, "mujoco export");
  CheckName("the body name", where.name);
  // The principal axes, a proper rotation (R's columns), and the moments along them.
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(p.inertia_com);
  Mat3 R = eig.eigenvectors();
  if (R.determinant() < 0.0) R.col(2) = -R.col(2);
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  Vec3 d = eig.eigenvalues();  // ascending
  // MuJoCo's compiler refuses principal moments that break A + B >= C even by rounding; a payload on
  // the boundary of the physical set (a flat body, or an estimate projected onto it) has A + B = C up
  // to rounding. Within 1e-12 of the largest moment, C is set to A + B (a change far below any
  // estimate's std); beyond that the payload is not physically consistent and is refused.
  if (!(d[0] > 0.0)) {
    throw std::domain_error("mujoco export: a principal moment of inertia is not positive (" + RoundTripText(d[0]) +
                            " kg·m²): not a physical body");
  }
  if (d[0] + d[1] < d[2]) {
    if (d[2] - (d[0] + d[1]) > 1e-12 * d[2]) {
      throw std::domain_error("mujoco export: the principal moments " + RoundTripText(d) +
                              " break the triangle inequality A + B >= C: not a physical body");
    }
    d[2] = d[0] + d[1];
  }
  return "<!-- heft export: " + p.frame + " -->\n<body name=\"" + where.name + "\">\n  <inertial pos=\"" +
         RoundTripText(p.com) + "\" mass=\"" + RoundTripText(p.mass) + "\" quat=\"" + RoundTripText(q.w()) + " " +
         RoundTripText(q.x()) + " " + RoundTripText(q.y()) + " " + RoundTripText(q.z()) + "\" diaginertia=\"" +
         RoundTripText(d) + "\"/>\n</body>\n";
}

std::string AttachToUrdf(const std::string& urdf, const std::string& source, const ExportPayload& p,
                         const ModelPlacement& where) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf);
  if (!model) throw std::invalid_argument(source + ": urdfdom cannot read it as a URDF (its messages above say why)");
  if (!model->getLink(where.parent)) {
    std::string links;
    std::vector<urdf::LinkSharedPtr> all;
    model->getLinks(all);
    for (std::size_t i = 0; i < all.size() && i < 30; ++i) links += (i ? ", " : "") + all[i]->name;
    throw std::invalid_argument(source + ": no link '" + where.parent + "' to attach the payload to (--parent); its links: " + links);
  }
  if (model->getLink(where.name)) {
    throw std::invalid_argument(source + ": a link named '" + where.name + "' exists already; choose another with --name");
  }
  if (model->getJoint(where.name + "_joint")) {
    throw std::invalid_argument(source + ": a joint named '" + where.name + "_joint' exists already; choose another --name");
  }
  const std::size_t end = urdf.rfind("</robot>");
  if (end == std::string::npos) throw std::invalid_argument(source + ": no closing </robot>");
  std::string out = urdf.substr(0, end) + ExportUrdfLink(p, where) + urdf.substr(end);
  const urdf::ModelInterfaceSharedPtr check = urdf::parseURDF(out);
  if (!check || !check->getLink(where.name)) {
    throw std::invalid_argument(source + ": urdfdom does not read the model with the payload attached");
  }
  return out;
}

std::string AttachToMujoco(const std::string& mjcf, const std::string& source, const ExportPayload& p,
                           const ModelPlacement& where) {
  CheckName("the parent body", where.parent);
  const std::string body = ExportMujocoBody(p, where);
  const std::vector<Tag> tags = Tags(mjcf, source);
  const Tag* parent = nullptr;
  int parents = 0;
  for (const Tag& t : tags) {
    if (t.closing) continue;
    if (t.element == "body" && t.name_attribute == where.name) {
      throw std::invalid_argument(source + ": a body named '" + where.name + "' exists already; choose another with --name");
    }
    const bool match = where.parent == "world" ? t.element == "worldbody" : t.element == "body" && t.name_attribute == where.parent;
    if (match) {
      ++parents;
      if (parent == nullptr) parent = &t;
    }
  }
  if (parents == 0) {
    std::string names;
    int shown = 0;
    for (const Tag& t : tags) {
      if (!t.closing && t.element == "body" && !t.name_attribute.empty() && shown < 30) {
        names += (shown++ ? ", " : "") + t.name_attribute;
      }
    }
    throw std::invalid_argument(source + ": no " + (where.parent == "world" ? std::string("<worldbody>") : "body named '" + where.parent + "'") +
                                " to attach the payload to (--parent; bodies in <include>d files are not searched); its "
                                "named bodies: " +
                                (names.empty() ? std::string("none") : names));
  }
  if (parents > 1) {
    throw std::invalid_argument(source + ": " + std::to_string(parents) + " elements match --parent " + where.parent);
  }
  if (parent->self_closing) {
    // <body … /> becomes <body …>BODY</body>
    std::string open = mjcf.substr(parent->begin, parent->end - parent->begin);
    open.erase(open.size() - 2, 1);  // the '/' before '>'
    const std::string element = parent->element;
    return mjcf.substr(0, parent->begin) + open + "\n" + body + "</" + element + ">" + mjcf.substr(parent->end);
  }
  return mjcf.substr(0, parent->end) + "\n" + body + mjcf.substr(parent->end);
}

}  // namespace heft
