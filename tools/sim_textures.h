// Textures for synthetic buildings: painted walls, floor tiles, ceiling panels, signs with a
// POI's name, people's clothes. Built from real photos where given, drawn otherwise.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core/mat.hpp>

namespace camnav::tools {

// Photos from Debian's opencv-doc that camnav sim uses when a scenario names none (the visual
// vocabulary is trained on other photos: see `camnav vocabulary`).
inline constexpr const char* kDefaultLogos[] = {
    "graf1.png",        "starry_night.jpg", "fruits.jpg", "building.jpg",
    "butterfly.jpg",    "HappyFish.jpg",    "home.jpg",   "aero3.jpg",
    "squirrel_cls.jpg", "messi5.jpg",       "baboon.jpg", "leuvenA.jpg"};
inline constexpr const char* kDefaultClothes[] = {"baboon.jpg", "fruits.jpg", "starry_night.jpg",
                                                  "orange.jpg", "apple.jpg",  "pic1.png"};
inline constexpr const char* kDefaultWallPhoto = "stuff.jpg";
inline constexpr const char* kDefaultFloorPhoto = "blox.jpg";

// Pale paint with a faint texture taken from `photo` (or drawn noise when empty).
cv::Mat WallTexture(const cv::Mat& photo, uint64_t seed);
// Square tiles with grout lines; 4 x 4 tiles per texture.
cv::Mat FloorTexture(const cv::Mat& photo, uint64_t seed);
// White ceiling panels with their grid.
cv::Mat CeilingTexture();
// A sign plate: a coloured band, `logo` on the left (if any) and `text`, for a sign of
// width_m x height_m.
cv::Mat SignTexture(const std::string& text, const cv::Mat& logo, double width_m, double height_m,
                    uint64_t seed);
// A crop of `photo` for a person's clothes, width x height pixels.
cv::Mat ClothesTexture(const cv::Mat& photo, int width, int height, uint64_t seed);

}  // namespace camnav::tools
