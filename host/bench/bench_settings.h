// `gaintune bench --set key=value[,key=value]`: one setting of the tuner by its name
// (gt_tuner_settings_set: the names of gaintuned's [tuner] keys), applied to every method of the
// study. False with *err naming the key and the rule when the name is unknown or the value
// malformed or out of range; gt_tuner_settings_validate checks the whole set afterwards.
#ifndef GT_HOST_BENCH_SETTINGS_H
#define GT_HOST_BENCH_SETTINGS_H

#include <string>

#include "gaintune/gt_tuner.h"

bool bench_apply_set(gt_tuner_settings *s, const std::string &kv, std::string *err);

#endif
