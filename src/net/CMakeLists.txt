# staff_net: ZeroMQ: the XPUB publisher, the PULL/SUB packet sources, ZAP and CURVE (libzmq
# through cppzmq).
staff_add_library(net
  SOURCES Publisher.cpp ZmqPacketSource.cpp ZapHandler.cpp CurveKeys.cpp ControlServer.cpp
  PUBLIC_DEPS staff::core staff::config staff::ops staff::proto Threads::Threads
  PRIVATE_DEPS cppzmq)
