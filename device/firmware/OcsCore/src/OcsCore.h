// OcsCore, the correction unit's portable core as an Arduino library: this header
// names the library to the Arduino build (a sketch's #include <OcsCore.h> finds it)
// and includes what a board's glue uses. Its sources are in ocs/, beside it: only this
// one name is on a sketch's include path, so none of theirs (wire.h, link.h) can stand
// for another library's header (Wire.h, on a file system blind to case).
#pragma once
#include "ocs/checksum.h"
#include "ocs/cobs.h"
#include "ocs/device.h"
#include "ocs/link.h"
#include "ocs/page_ring.h"
#include "ocs/sha256.h"
