// `gaintune bench --set key=value[,key=value]`: one setting of the tuner by name, applied to
// every method of the study (host/bench/bench_settings.cpp lists the keys). False with *err
// naming the key or value when it is unknown or malformed; nothing is validated here
// (gt_tuner_settings_validate does that for the whole set).
#ifndef GT_HOST_BENCH_SETTINGS_H
#define GT_HOST_BENCH_SETTINGS_H

#include <string>

#include "gaintune/gt_tuner.h"

bool bench_apply_set(gt_tuner_settings *s, const std::string &kv, std::string *err);

#endif
