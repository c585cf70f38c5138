// The `<disable_collisions>` pairs of an SRDF (MoveIt's semantic robot
// description), read with tinyxml2: the link pairs its setup assistant found
// never, always or adjacently in contact, which the collision checker leaves
// out as it does the cell's own disable_collisions.
#include "coverpath/core/exceptions.h"
#include "coverpath/robot/serial_chain.h"

#include <tinyxml2.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace coverpath {
namespace fs = std::filesystem;

std::vector<std::pair<std::string, std::string>> read_srdf_disabled_pairs(const fs::path& srdf,
                                                                          const SerialChain& chain) {
  auto fail = [&](int line, const std::string& problem) -> void {
    throw CellError(srdf.string() + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + problem);
  };
  std::error_code ec;
  if (!fs::is_regular_file(srdf, ec)) {
    fail(0, "cannot be opened as a file; robot.srdf names the arm's SRDF, relative to the cell file");
  }
  std::ifstream in(srdf, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in && !in.eof()) fail(0, "cannot be read");
  tinyxml2::XMLDocument doc;
  if (doc.Parse(text.str().c_str(), text.str().size()) != tinyxml2::XML_SUCCESS) {
    fail(doc.ErrorLineNum(), std::string("is not well-formed XML (") + doc.ErrorStr() + ")");
  }
  const tinyxml2::XMLElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Name()) != "robot") {
    fail(robot != nullptr ? robot->GetLineNum() : 0, "is not an SRDF: its root element must be <robot>");
  }
  if (const char* name = robot->Attribute("name"); name != nullptr && !chain.name.empty() && chain.name != name) {
    fail(robot->GetLineNum(), std::string("describes the robot '") + name + "', and the URDF '" + chain.name +
                                  "': give the SRDF written for this URDF");
  }
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const tinyxml2::XMLElement* e = robot->FirstChildElement("disable_collisions"); e != nullptr;
       e = e->NextSiblingElement("disable_collisions")) {
    const char* a = e->Attribute("link1");
    const char* b = e->Attribute("link2");
    if (a == nullptr || b == nullptr) fail(e->GetLineNum(), "<disable_collisions> needs both link1 and link2");
    for (const char* link : {a, b}) {
      if (std::find(chain.links.begin(), chain.links.end(), link) == chain.links.end()) {
        fail(e->GetLineNum(), std::string("<disable_collisions> names the link '") + link + "', which " +
                                  chain.source.string() + " does not have: is this the SRDF of that URDF?");
      }
    }
    pairs.emplace_back(a, b);
  }
  return pairs;
}

}  // namespace coverpath
