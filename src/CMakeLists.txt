# Per-stage libraries, layered downward only (see docs/architecture.md).
add_subdirectory(core)
add_subdirectory(telemetry)
add_subdirectory(frames)
add_subdirectory(calibration)
add_subdirectory(pipeline)
add_subdirectory(monitors)
add_subdirectory(simulation)
add_subdirectory(transport)
