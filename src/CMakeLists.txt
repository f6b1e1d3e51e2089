# Per-stage libraries, layered downward only (see docs/architecture.md).
add_subdirectory(core)
add_subdirectory(telemetry)
add_subdirectory(frames)
add_subdirectory(calibration)
add_subdirectory(pipeline)
add_subdirectory(simulation)
add_subdirectory(products)
# The service libraries, in this order (each uses only those before it; tests/architecture):
add_subdirectory(config)
add_subdirectory(ops)
add_subdirectory(net)
add_subdirectory(journal)
add_subdirectory(daemon)
