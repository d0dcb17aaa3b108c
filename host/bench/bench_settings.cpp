// `gaintune bench --set key=value`: a tuner setting by its name (contract in bench_settings.h).
#include "bench_settings.h"

bool bench_apply_set(gt_tuner_settings *s, const std::string &kv, std::string *err) {
    size_t eq = kv.find('=');
    if (eq == std::string::npos) { *err = "expected key=value in '" + kv + "'"; return false; }
    const std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
    const char *why = nullptr;
    if (gt_tuner_settings_set(s, k.c_str(), v.c_str(), &why) != GT_OK) {
        char probe[8];
        if (gt_tuner_settings_get(s, k.c_str(), probe, sizeof probe) < 0) {
            *err = "unknown setting '" + k + "' (the settings:";
            for (int i = 0; gt_tuner_settings_name(i); ++i) *err += std::string(i ? ", " : " ") + gt_tuner_settings_name(i);
            *err += ")";
        } else {
            *err = "'" + kv + "': " + (why ? why : "refused");
        }
        return false;
    }
    return true;
}
