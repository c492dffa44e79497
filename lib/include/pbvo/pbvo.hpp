/// @file pbvo.hpp
/// @brief Umbrella header: everything a user of the pbvo core needs.
#pragma once

#include "pbvo/atomic_file.hpp"
#include "pbvo/blend.hpp"
#include "pbvo/error.hpp"
#include "pbvo/format.hpp"
#include "pbvo/generators.hpp"
#include "pbvo/influence.hpp"
#include "pbvo/kernel.hpp"
#include "pbvo/math.hpp"
#include "pbvo/octree.hpp"
#include "pbvo/point_field.hpp"
#include "pbvo/point_io.hpp"
#include "pbvo/point_set.hpp"
#include "pbvo/version.hpp"
