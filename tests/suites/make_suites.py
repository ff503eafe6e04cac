#!/usr/bin/env python3
"""Writes the evaluation suites of tests/suites/ (scenario files for camnav sim / camnav eval).

  isat-distance/   phone 5, 10, 15, 20 m from the POI at 15 deg (iSAT Fig. 15)
  isat-angle/      15, 30, 45, 60 deg at the POI at 5 m (iSAT Fig. 16)
  isat-resolution/ the same poses with a 720p and a 1080p phone (iSAT Table 2)
  selection/       the mall's signs seen by 4 cameras, for camera selection (bag of words)
  walks/           walks through the four buildings, for tracking and navigation
Every sweep also has negative frames: the phone looks at a POI no camera sees, or at a bare wall;
a fix there is a false fix. Feature types (BRISK, ORB, SIFT) are an option of camnav eval, not
of the rendering. Run it after changing a suite; the files are committed.
"""
import json, os

HERE = os.path.dirname(os.path.abspath(__file__))
PHONE_720 = {"width": 1280, "height": 720, "fx": 1000, "fy": 1000, "cx": 640, "cy": 360}
# The walks' phones: VGA, as the web client sends frames and as the tracking is measured.
PHONE_VGA = {"width": 640, "height": 480, "fx": 520, "fy": 520, "cx": 320, "cy": 240}
PHONE_1080 = {"width": 1920, "height": 1080, "fx": 1500, "fy": 1500, "cx": 960, "cy": 540}
HEIGHTS = [1.3, 1.5, 1.7]

def scenario(name, building, poses=(), walks=(), phone=PHONE_720, people=0, days=None, seed=1):
    doc = {"format": "camnav.scenario/1", "name": name, "building": building, "seed": seed,
           "posters": 4, "people": {"count": people},
           "phone": {"intrinsics": phone, "response": {"noise_sigma": 2.0}, "jpeg_quality": 85},
           "cameras": {"fps": 1, "response": {"noise_sigma": 1.5}}}
    if days:
        doc["days"] = days
    if walks:
        doc["walks"] = list(walks)
    if poses:
        doc["poses"] = list(poses)
    return doc

def negatives():
    return [
        {"id": "neg-unseen-poi", "poi": "stand-c-sign", "distance_m": 6, "angle_deg": 10, "height_m": 1.5},
        {"id": "neg-unseen-poi-far", "poi": "stand-c-sign", "distance_m": 10, "angle_deg": -20, "height_m": 1.4},
        {"id": "neg-bare-wall-east", "position": [30, 4, 1.5], "yaw_deg": -60, "pitch_deg": 5, "roll_deg": 0},
        {"id": "neg-bare-wall-south", "position": [26, 6, 1.5], "yaw_deg": -100, "pitch_deg": 8, "roll_deg": 2},
    ]

def sweep_poses(poi, distances, angles):
    poses = []
    for d in distances:
        for a in angles:
            for side in (1, -1):
                for h in HEIGHTS:
                    poses.append({"id": "d%g-a%+g-h%g" % (d, side * a, h), "poi": poi,
                                  "distance_m": d, "angle_deg": side * a, "height_m": h})
    return poses

HALL = "../../../floorplans/exhibition-hall/building.json"
MALL = "../../../floorplans/mall-atrium/building.json"
MALL_SIGNS = ["bookshop-sign", "shoe-store-sign", "pharmacy-sign", "bakery-sign", "florist-sign",
              "phone-shop-sign", "electronics-sign", "food-court-banner"]

def selection_poses():
    """One to two frames per sign of the mall (4 cameras), and the two signs no camera sees."""
    poses = []
    for i, poi in enumerate(MALL_SIGNS):
        for d, a in ((5, 15), (8, -20)):
            poses.append({"id": "%s-d%g-a%+g" % (poi, d, a), "poi": poi, "distance_m": d,
                          "angle_deg": a, "height_m": HEIGHTS[i % 3]})
    for poi in ("toy-shop-sign", "opticians-sign"):
        poses.append({"id": "neg-%s" % poi, "poi": poi, "distance_m": 6, "angle_deg": 10,
                      "height_m": 1.5})
    return poses
SUITES = {
    "isat-distance/exhibition-hall.scenario.json":
        scenario("isat-distance", HALL, sweep_poses("stand-a-sign", [5, 10, 15, 20], [15]) + negatives()),
    "isat-angle/exhibition-hall.scenario.json":
        scenario("isat-angle", HALL, sweep_poses("stand-a-sign", [5], [15, 30, 45, 60]) + negatives()),
    "isat-resolution/exhibition-hall-720p.scenario.json":
        scenario("isat-resolution-720p", HALL, sweep_poses("stand-a-sign", [5, 10], [15]) + negatives()),
    "isat-resolution/exhibition-hall-1080p.scenario.json":
        scenario("isat-resolution-1080p", HALL, sweep_poses("stand-a-sign", [5, 10], [15]) + negatives(),
                 phone=PHONE_1080),
    "selection/mall-atrium.scenario.json": scenario("selection-mall", MALL, selection_poses()),
    "walks/demo-office.scenario.json": scenario(
        "walks-demo-office", "../../../floorplans/demo/building.json", people=3, phone=PHONE_VGA,
        days=[{"ambient": 0.35}, {"ambient": 0.28, "light_scale": 1.3, "tint": [0.92, 1.0, 1.08]}],
        walks=[
            {"id": "entrance-to-room-209", "waypoints": [[1.5, 3], [8, 6.5], [21, 6.5], [21, 5.2]],
             "to": "Room 209", "fps": 10},
            {"id": "meeting-room-to-reception", "waypoints": [[28, 7.8], [28, 6.5], [8, 6.5], [5, 10.5]],
             "to": "reception", "fps": 10, "day": 1, "look_at": "corridor-sign-east"},
            {"id": "lobby-to-meeting-room", "waypoints": [[4, 11], [8, 6.5], [28, 6.5], [28, 7.8]],
             "to": "Meeting room", "fps": 10, "look_at": "reception-sign"},
        ]),
    "walks/hotel-lobby.scenario.json": scenario(
        "walks-hotel-lobby", "../../../floorplans/hotel-lobby/building.json", people=4, phone=PHONE_VGA,
        walks=[
            {"id": "door-to-elevators", "waypoints": [[12, 0.8], [12, 4], [20, 4], [21, 8.5]],
             "to": "Elevators", "fps": 10},
            {"id": "door-to-reception", "waypoints": [[12, 0.8], [12, 4], [13, 9], [12, 13], [17, 14.5]],
             "to": "Reception desk", "fps": 10},
        ]),
    "walks/mall-atrium.scenario.json": scenario(
        "walks-mall-atrium", "../../../floorplans/mall-atrium/building.json", people=8, phone=PHONE_VGA,
        walks=[
            {"id": "entrance-to-pharmacy", "waypoints": [[20, 1], [20, 7], [20, 11], [28, 11], [28, 19], [25, 21.8]],
             "to": "Pharmacy", "fps": 10},
            {"id": "entrance-to-food-court", "waypoints": [[20, 1], [20, 11], [13, 11], [11, 15], [5, 15]],
             "to": "Food court", "fps": 10},
            {"id": "bookshop-to-electronics", "waypoints": [[5, 21.8], [13, 19], [20, 19], [28, 19], [29, 15], [31.8, 15]],
             "to": "Electronics", "fps": 10},
            {"id": "food-court-to-toy-shop", "waypoints": [[5, 15], [11, 15], [13, 19], [20, 19], [28, 19], [35, 21.5]],
             "to": "Toy shop", "fps": 10, "look_at": "food-court-banner"},
            {"id": "entrance-to-opticians", "waypoints": [[20, 1], [20, 7], [20, 11], [28, 11], [35, 8.5]],
             "to": "Opticians", "fps": 10},
        ]),
    "walks/exhibition-hall.scenario.json": scenario(
        "walks-exhibition-hall", HALL, people=5, phone=PHONE_VGA,
        walks=[
            {"id": "entrance-to-stand-a", "waypoints": [[18, 1.5], [18, 14], [18, 25.5]], "to": "Stand A", "fps": 10},
            {"id": "stand-a-to-stand-b", "waypoints": [[18, 25.5], [18, 14], [2.5, 14]], "to": "Stand B", "fps": 10,
             "look_at": "stand-a-sign"},
        ]),
}

def main():
    for rel, doc in SUITES.items():
        path = os.path.join(HERE, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            json.dump(doc, f, indent=1)
            f.write("\n")
    print("wrote %d scenarios" % len(SUITES))

if __name__ == "__main__":
    main()
