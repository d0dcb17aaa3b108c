#!/usr/bin/env bash
# The lcm-spy jar ($BUILD/share/gaintune_types.jar, made by `make`) holds every gtmsg type and
# LCM's ClassDiscoverer finds them (what lcm-spy does to find types; no display needed).
set -u
jar=${BUILD:-build}/share/gaintune_types.jar
[ -f "$jar" ] || { echo "not ok 1 - $jar missing (run make)"; exit 1; }
out=$(CLASSPATH=$jar timeout 60 java -cp /usr/share/java/lcm.jar lcm.util.ClassDiscoverer 2>&1)
n=0; fail=0
for t in gains_t ack_t report_t rig_state_t rig_status_t host_heartbeat_t tuner_status_t excite_t; do
  n=$((n + 1))
  if echo "$out" | grep -q "gtmsg\.$t"; then echo "ok $n - lcm-spy finds gtmsg.$t"
  else echo "not ok $n - lcm-spy does not find gtmsg.$t"; fail=1; fi
done
exit $fail
