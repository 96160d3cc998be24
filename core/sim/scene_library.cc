// The scene library's registry: family names, their sensors and params.
#include "absl/strings/str_cat.h"
#include "core/sim/scenes.h"

namespace percept::sim {

const std::vector<std::string>& SceneFamilies() {
  static const std::vector<std::string> families = {"facade", "tabletop", "room", "kitchen",
                                                    "localization"};
  return families;
}

std::vector<std::string> FamilySensors(std::string_view family) {
  if (family == "facade" || family == "localization") return {"laser"};
  if (family == "tabletop") return {"tof", "kinect"};
  if (family == "room") return {"kinect"};
  if (family == "kitchen") return {"laser", "kinect"};
  return {};
}

absl::StatusOr<ParamList> FamilyParams(std::string_view family, SceneOptions* o) {
  if (family == "facade") {
    FacadeOptions& f = o->facade;
    return ParamList{{"width", &f.width},
                     {"floors", &f.floors},
                     {"window_kinds", &f.window_kinds},
                     {"trees", &f.trees},
                     {"roof_windows", &f.roof_windows},
                     {"standoff", &f.standoff}};
  }
  if (family == "tabletop") {
    TabletopOptions& t = o->tabletop;
    return ParamList{{"objects", &t.objects},
                     {"hot_probability", &t.hot_probability},
                     {"cold_probability", &t.cold_probability},
                     {"touching_probability", &t.touching_probability},
                     {"view_distance", &t.view_distance}};
  }
  if (family == "room") {
    RoomOptions& r = o->room;
    return ParamList{{"objects", &r.objects},
                     {"stacked_probability", &r.stacked_probability},
                     {"ground", &r.ground}};
  }
  if (family == "kitchen") {
    KitchenOptions& k = o->kitchen;
    return ParamList{
        {"units", &k.units}, {"wall_cupboards", &k.wall_cupboards}, {"table", &k.table}};
  }
  if (family == "localization") {
    LocalizationOptions& l = o->localization;
    return ParamList{{"chairs", &l.chairs},           {"kurts", &l.kurts},
                     {"volksbots", &l.volksbots},     {"people", &l.people},
                     {"fixed_sizes", &l.fixed_sizes}, {"person_model", &l.person_model}};
  }
  return absl::NotFoundError(absl::StrCat("unknown scene family '", std::string(family),
                                          "' (facade, tabletop, room, kitchen, localization)"));
}

absl::StatusOr<Scene> MakeScene(std::string_view family, const SceneOptions& o) {
  if (family == "facade") return MakeFacade(o.facade, o.seed);
  if (family == "tabletop") return MakeTabletop(o.tabletop, o.seed);
  if (family == "room") return MakeRoom(o.room, o.seed);
  if (family == "kitchen") return MakeKitchen(o.kitchen, o.seed);
  if (family == "localization") return MakeLocalization(o.localization, o.seed);
  return absl::NotFoundError(absl::StrCat("unknown scene family '", std::string(family),
                                          "' (facade, tabletop, room, kitchen, localization)"));
}

}  // namespace percept::sim
