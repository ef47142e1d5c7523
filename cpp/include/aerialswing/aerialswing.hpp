// aerialswing core: umbrella header (primitives, certified feasibility, batch loops, whole body).
#pragma once

#include "ball.hpp"
#include "batch.hpp"
#include "config.hpp"
#include "feasibility.hpp"
#include "polynomial.hpp"
#include "primitive.hpp"
#include "wholebody.hpp"
