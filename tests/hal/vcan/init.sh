#!/bin/busybox sh
# /init of the vcan test VM. Brings up vcan0, runs the test named by XD_TEST (kernel command line),
# prints the candump log of the run and a marker with the exit status, and powers off.
/bin/busybox --install -s /bin
export PATH=/bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev 2>/dev/null
mkdir -p /tmp
for m in can-dev can can-raw vcan; do
  insmod "/lib/modules/$m.ko" || echo "init: insmod $m failed"
done
ip link add dev vcan0 type vcan && ip link set up vcan0 || echo "init: vcan0 setup failed"
echo "init: $(cat /sys/class/net/vcan0/mtu 2>/dev/null) mtu on vcan0"
# Every frame on the bus, as the HIL log (can-utils' own candump, started before the test).
candump -L -r 8388608 vcan0 > /tmp/candump.log 2>/tmp/candump.err &
dump=$!
sleep 0.3
args="$(echo "${XD_ARGS:-}" | tr ',' ' ')"
echo "init: running $XD_TEST $args"
"/bin/$XD_TEST" $args
rc=$?
sleep 0.2
kill $dump 2>/dev/null
wait $dump 2>/dev/null
echo "XD_CANDUMP_BEGIN"
cat /tmp/candump.log
echo "XD_CANDUMP_END"
echo
echo "XD_VCAN_EXIT=$rc"
poweroff -f
