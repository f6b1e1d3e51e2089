# staff_net: real sockets on loopback tcp and ipc (ephemeral ports, ipc paths under the test temp
# dir): the publisher, the packet sources, CURVE and ZAP.
staff_add_test(net_tests SOURCES Publisher_test.cpp ZmqPacketSource_test.cpp Curve_test.cpp ControlServer_test.cpp
  DEPS staff::net staff::daemon staff_test_support cppzmq LABELS net)
