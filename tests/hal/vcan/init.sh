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
# vcan0: the bus under test. vcan1: the far side of the closed-loop scenarios' fault proxy.
for bus in vcan0 vcan1; do
  ip link add dev $bus type vcan && ip link set up $bus || echo "init: $bus setup failed"
done
echo "init: $(cat /sys/class/net/vcan0/mtu 2>/dev/null) mtu on vcan0"
# Every frame on both buses, as the HIL log (can-utils' own candump, started before the test).
candump -L -r 8388608 vcan0 vcan1 > /tmp/candump.log 2>/tmp/candump.err &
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
