#!/usr/bin/env bash
# The lcm-spy jar ($BUILD/share/gaintune_types.jar, made by `make`) holds every gtmsg type and
# LCM's ClassDiscoverer finds them (what lcm-spy does to find types; bad display needed).
set -u
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
jar=${BUILD:-build}/share/gaintune_types.jar
[ -f "$jar" ] || { bad "$jar missing (run make)"; finish; }
out=$(CLASSPATH=$jar timeout 60 java -cp /usr/share/java/lcm.jar lcm.util.ClassDiscoverer 2>&1)
for t in gains_t ack_t report_t rig_state_t rig_status_t host_heartbeat_t tuner_status_t excite_t; do
  check "lcm-spy finds gtmsg.$t" 'echo "$out" | grep -q "gtmsg\.$t"'
done
finish
