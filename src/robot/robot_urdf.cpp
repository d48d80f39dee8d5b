// URDF → RobotModel (DhConvention::kJointOrigins) with urdfdom.

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <regex>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "heft/inertia/inertial_parameters.hpp"
#include "heft/io/line_reader.hpp"
#include "heft/io/xml_scan.hpp"
#include "heft/robot/robot_loader.hpp"

namespace heft {

namespace {


[[noreturn]] void Fail(const std::string& path, const std::string& element, const std::string& problem) {
  throw RobotModelError(path, 0, 0, element, path + ": " + (element.empty() ? "" : element + ": ") + problem);
}

std::string LinkName(const std::string& name) { return "link '" + name + "'"; }
std::string JointName(const std::string& name) { return "joint '" + name + "'"; }

Pose ToPose(const urdf::Pose& p) {
  double x = 0, y = 0, z = 0, w = 1;
  p.rotation.getQuaternion(x, y, z, w);
  Pose X = Pose::Identity();
  X.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  X.translation() = Vec3(p.position.x, p.position.y, p.position.z);
  return X;
}

/// The link's <inertial> as parameters about the link frame origin, in link axes: the URDF gives the
/// COM (origin xyz), the orientation of the inertia frame (origin rpy) and the inertia about the COM
/// in that frame, so I_link = R·I·Rᵀ (the same conversion as FromUrdf in converters.hpp).
InertialParameters LinkInertial(const std::string& path, const urdf::Link& link) {
  if (!link.inertial) return {};
  const urdf::Inertial& in = *link.inertial;
  Mat3 I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const Pose X = ToPose(in.origin);
  const Mat3 I_link = X.linear() * I * X.linear().transpose();
  const Vec3 c = X.translation();
  if (!std::isfinite(in.mass) || !I_link.allFinite() || !c.allFinite()) {
    Fail(path, LinkName(link.name), "<inertial> has a non-finite value");
  }
  // Parallel axis by hand rather than FromMassComInertia, so that a negative mass reaches Validate
  // (which names it) instead of failing here.
  Vector10d phi;
  phi[kMass] = in.mass;
  phi.segment<3>(kMcx) = in.mass * c;
  const Mat3 shift = in.mass * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
  phi.segment<6>(kIxx) = ElementsFromInertia(I_link + shift);
  return InertialParameters(phi);
}

/// While alive, collects the errors urdfdom logs through console_bridge instead of printing them.
class ConsoleErrors : public console_bridge::OutputHandler {
 public:
  ConsoleErrors() : lock_(Mutex()) { console_bridge::useOutputHandler(this); }
  ~ConsoleErrors() override { console_bridge::restorePreviousOutputHandler(); }
  ConsoleErrors(const ConsoleErrors&) = delete;
  ConsoleErrors& operator=(const ConsoleErrors&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR) return;
    std::string line = text;
    while (!line.empty() && (line.back() == '\n' || line.back() == ' ')) line.pop_back();
    if (text_.size() < 2000) text_ += (text_.empty() ? "" : "; ") + PrintableText(line, 300);
  }
  const std::string& text() const noexcept { return text_; }

 private:
  static std::mutex& Mutex() {
    static std::mutex m;  // console_bridge's handler is global
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  std::string text_;
};

/// Checks the XML's element nesting and count against kMaxUrdfDepth and kMaxUrdfElements before
/// urdfdom parses it (its XML parser recurses once per level: 50 000 nested elements overflow the
/// stack). A light scan: comments, CDATA, processing instructions and declarations are skipped,
/// quoted attribute values may hold '>'; malformed XML is left to the parser to name.
void CheckXmlShape(const std::string& path, std::string_view xml) {
  std::size_t depth = 0, elements = 0, line = 1;
  const std::size_t n = xml.size();
  const auto skip_to = [&](std::size_t from, std::string_view end) {
    const std::size_t at = xml.find(end, from);
    return at == std::string_view::npos ? n : at + end.size();
  };
  std::size_t counted_to = 0;  // xml[0, counted_to) is counted in `line`
  const auto line_at = [&](std::size_t pos) {
    for (; counted_to < pos && counted_to < n; ++counted_to) line += xml[counted_to] == '\n' ? 1 : 0;
    return line;
  };
  std::size_t i = 0;
  while (i < n) {
    const std::size_t lt = xml.find('<', i);
    if (lt == std::string_view::npos) break;
    if (const auto section = XmlSkippedSectionAt(xml, lt)) {
      i = skip_to(section->body, section->end_mark);
    } else if (xml.substr(lt, 2) == "</") {
      if (depth > 0) --depth;
      i = skip_to(lt + 2, ">");
    } else {
      const std::size_t k = XmlTagEnd(xml, lt);
      const bool self_closing = k < n && k > lt + 1 && xml[k - 1] == '/';
      if (++elements > kMaxUrdfElements) {
        Fail(path, "", "line " + std::to_string(line_at(lt)) + ": more than " + std::to_string(kMaxUrdfElements) +
                           " XML elements, the most heft reads from a URDF");
      }
      if (!self_closing && ++depth > kMaxUrdfDepth) {
        Fail(path, "", "line " + std::to_string(line_at(lt)) + ": XML elements nested more than " +
                           std::to_string(kMaxUrdfDepth) + " deep, the most heft reads from a URDF");
      }
      i = k < n ? k + 1 : n;
    }
  }
}

/// Every link's <inertial>, also of links off the loaded path: a mass or inertia that is not a finite
/// number is an error in the file, whichever link it is on (a negative mass on the path is named by
/// RobotModel::Validate).
void CheckAllInertials(const std::string& path, const urdf::ModelInterface& urdf) {
  for (const auto& [name, link] : urdf.links_) {
    if (!link || !link->inertial) continue;
    const urdf::Inertial& in = *link->inertial;
    if (!std::isfinite(in.mass)) Fail(path, LinkName(name), "<mass value> is not a finite number");
    for (const double v : {in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz}) {
      if (!std::isfinite(v)) Fail(path, LinkName(name), "<inertia> has a value that is not a finite number");
    }
  }
}

}  // namespace

RobotModel LoadRobotUrdf(const std::string& path, const UrdfOptions& options) {
  std::string xml;
  try {
    xml = ReadBoundedFile(path, kMaxUrdfBytes, "file");
  } catch (const LogFormatError& e) {
    throw RobotModelError(path, 0, 0, "", e.what());
  }
  CheckXmlShape(path, xml);
  urdf::ModelInterfaceSharedPtr urdf;
  std::string complaints;
  try {
    // urdfdom reports what it cannot read on the console and goes on without it (a link whose
    // <mass value="nan"> is "not a float" loses its whole <inertial>): each such error is fatal here.
    const ConsoleErrors errors;
    urdf = urdf::parseURDF(xml);
    complaints = errors.text();
  } catch (const std::exception& e) {
    Fail(path, "", std::string("urdfdom could not parse the file as URDF: ") + e.what());
  }
  if (!urdf) {
    Fail(path, "", "urdfdom could not parse the file as URDF" + (complaints.empty() ? "" : ": " + complaints));
  }
  if (!complaints.empty()) Fail(path, "", "urdfdom could not read all of the file: " + complaints);
  CheckAllInertials(path, *urdf);

  // Base and tip.
  urdf::LinkConstSharedPtr base = options.base_link.empty() ? urdf->getRoot() : urdf->getLink(options.base_link);
  if (!base) Fail(path, LinkName(options.base_link), "base_link is not a link of the URDF");
  urdf::LinkConstSharedPtr tip;
  if (options.tip.empty()) {
    std::vector<std::string> leaves;
    urdf::LinkConstSharedPtr leaf;
    std::function<void(const urdf::LinkConstSharedPtr&)> collect = [&](const urdf::LinkConstSharedPtr& l) {
      if (l->child_links.empty()) {
        leaves.push_back("'" + l->name + "'");
        leaf = l;
      }
      for (const auto& c : l->child_links) collect(c);
    };
    collect(base);
    if (leaves.size() != 1) {
      std::sort(leaves.begin(), leaves.end());
      std::string list;
      for (const auto& n : leaves) list += (list.empty() ? "" : ", ") + n;
      Fail(path, LinkName(base->name),
           "the tree below it has " + std::to_string(leaves.size()) + " leaves (" + list +
               "); name the sensor's link or joint in UrdfOptions::tip");
    }
    tip = leaf;
  } else if (urdf::LinkConstSharedPtr l = urdf->getLink(options.tip)) {
    tip = l;
  } else if (urdf::JointConstSharedPtr j = urdf->getJoint(options.tip)) {
    tip = urdf->getLink(j->child_link_name);
  } else {
    Fail(path, "tip '" + options.tip + "'", "is neither a link nor a joint of the URDF");
  }

  // The path base → tip, found by walking up from the tip.
  std::vector<urdf::JointConstSharedPtr> chain;
  std::set<std::string> on_path{base->name};
  for (urdf::LinkConstSharedPtr l = tip; l != base;) {
    on_path.insert(l->name);
    if (!l->parent_joint) {
      Fail(path, LinkName(tip->name), "is not below base link '" + base->name + "': no path from the base to the tip");
    }
    chain.push_back(l->parent_joint);
    l = urdf->getLink(l->parent_joint->parent_link_name);
  }
  std::reverse(chain.begin(), chain.end());

  RobotModel model;
  model.name = urdf->getName();
  model.convention = DhConvention::kJointOrigins;
  model.gravity_B = options.gravity_B;
  model.source = path;
  std::vector<InertialParameters> inertials;  // per moving link, about its frame
  std::vector<std::string> joint_names, child_names;

  // Adds the inertial of `link` (pose X_ML in the moving link frame M) and of every link rigidly
  // attached to it off the path; stops at the tip (what is below it, the sensor carries).
  std::function<void(const urdf::Link&, const Pose&, InertialParameters&)> add_rigid =
      [&](const urdf::Link& link, const Pose& X_ML, InertialParameters& sum) {
        sum.mutable_vector() += LinkInertial(path, link).Transformed(X_ML).vector();
        if (link.name == tip->name) return;
        for (const auto& j : link.child_joints) {
          if (on_path.count(j->child_link_name) || j->type != urdf::Joint::FIXED) continue;
          add_rigid(*urdf->getLink(j->child_link_name), X_ML * ToPose(j->parent_to_joint_origin_transform), sum);
        }
      };

  Pose X_MP = Pose::Identity();  // pose of the current link in the last moving link's frame (or in B)
  for (const auto& j : chain) {
    const urdf::LinkConstSharedPtr child = urdf->getLink(j->child_link_name);
    const Pose X_PJ = ToPose(j->parent_to_joint_origin_transform);
    switch (j->type) {
      case urdf::Joint::FIXED:
        X_MP = X_MP * X_PJ;
        if (!inertials.empty()) add_rigid(*child, X_MP, inertials.back());  // before any: part of the base
        break;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC: {
        LinkParameters l;
        l.type = j->type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
        l.origin = X_MP * X_PJ;
        const Vec3 axis(j->axis.x, j->axis.y, j->axis.z);
        if (!(axis.norm() > 1e-12) || !axis.allFinite()) Fail(path, JointName(j->name), "the joint axis is zero");
        l.axis = axis.normalized();
        if (j->limits) {
          if (j->type != urdf::Joint::CONTINUOUS) {
            l.limits.q_min = j->limits->lower;
            l.limits.q_max = j->limits->upper;
          }
          l.limits.dq_max = j->limits->velocity > 0 ? j->limits->velocity : JointLimits::kInf;
          l.limits.tau_max = j->limits->effort > 0 ? j->limits->effort : JointLimits::kInf;
        }
        model.links.push_back(l);
        joint_names.push_back(j->name);
        child_names.push_back(child->name);
        inertials.emplace_back();
        add_rigid(*child, Pose::Identity(), inertials.back());
        X_MP = Pose::Identity();
        break;
      }
      case urdf::Joint::FLOATING:
        Fail(path, JointName(j->name), "floating joints are not supported (a serial chain of revolute, continuous, "
                                       "prismatic and fixed joints is)");
      case urdf::Joint::PLANAR:
        Fail(path, JointName(j->name), "planar joints are not supported (a serial chain of revolute, continuous, "
                                       "prismatic and fixed joints is)");
      default:
        Fail(path, JointName(j->name), "unknown joint type");
    }
  }
  if (model.links.empty()) {
    Fail(path, "", "no revolute, continuous or prismatic joint between base link '" + base->name + "' and tip '" +
                       tip->name + "'");
  }
  model.X_NS = X_MP * options.X_tip_S;
  model.joint_names = joint_names;

  for (std::size_t i = 0; i < model.links.size(); ++i) {
    const InertialParameters& p = inertials[i];
    LinkParameters& l = model.links[i];
    l.mass = p.mass();
    if (l.mass != 0.0) {
      l.com = p.first_moment() / l.mass;
      const Mat3 shift = l.mass * (l.com.squaredNorm() * Mat3::Identity() - l.com * l.com.transpose());
      l.inertia_com = p.inertia_origin() - shift;
    } else {
      l.com.setZero();
      l.inertia_com = p.inertia_origin();
    }
  }

  try {
    model.Validate();
  } catch (const std::invalid_argument& e) {
    // Validate names "link N" (1-based) and "field 'F'": name the URDF joint and child link instead.
    const std::string msg = e.what();
    static const std::regex kLink(R"(, link (\d+)(, field '[^']+')?: )");
    std::smatch m;
    if (std::regex_search(msg, m, kLink)) {
      const std::size_t i = std::stoul(m[1].str()) - 1;
      if (i < joint_names.size()) {
        Fail(path, JointName(joint_names[i]) + " (child link '" + child_names[i] + "')",
             (m[2].matched ? m[2].str().substr(2) + ": " : std::string()) +
                 msg.substr(static_cast<std::size_t>(m.position(0)) + static_cast<std::size_t>(m.length(0))));
      }
    }
    Fail(path, "", msg);
  }
  return model;
}

}  // namespace heft
