# Deployment files (deploy/): Prometheus rules and configuration (promtool), the Grafana dashboard
# against the exported metric names, the systemd unit (systemd-analyze verify), the container and
# Kubernetes files (structure, shipped configurations loaded by the daemon's own loader). A tool
# that is not installed makes its test skip (exit 77) with the reason printed; nothing here needs
# Docker or a Kubernetes cluster (docs/deployment.md says what is and is not tested).
find_program(STAFF_PROMTOOL promtool PATHS /usr/bin NO_DEFAULT_PATH)
find_program(STAFF_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(_deploy ${PROJECT_SOURCE_DIR}/deploy)

function(staff_skip_test name reason)
  add_test(NAME ${name} COMMAND sh -c "echo 'SKIP: ${reason}'; exit 77")
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 LABELS deploy)
endfunction()

if(STAFF_PROMTOOL)
  add_test(NAME deploy_promtool_check_rules COMMAND ${STAFF_PROMTOOL} check rules ${_deploy}/prometheus/alerts.yml)
  # check config also loads the rule files it names (rule_files: alerts.yml).
  add_test(NAME deploy_promtool_check_config COMMAND ${STAFF_PROMTOOL} check config ${_deploy}/prometheus/prometheus.yml)
  add_test(NAME deploy_promtool_test_rules COMMAND ${STAFF_PROMTOOL} test rules ${_deploy}/prometheus/alerts_test.yml)
  set_tests_properties(deploy_promtool_check_rules deploy_promtool_check_config deploy_promtool_test_rules
                       PROPERTIES LABELS deploy)
  set_tests_properties(deploy_promtool_check_config PROPERTIES PASS_REGULAR_EXPRESSION "SUCCESS: 1 rule files found")
else()
  foreach(_t deploy_promtool_check_rules deploy_promtool_check_config deploy_promtool_test_rules)
    staff_skip_test(${_t} "promtool not installed (Debian package prometheus)")
  endforeach()
endif()

if(STAFF_DEBIAN_PYTHON3)
  add_test(NAME deploy_grafana_dashboard COMMAND ${STAFF_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_dashboard.py)
  set_tests_properties(deploy_grafana_dashboard PROPERTIES LABELS deploy)
else()
  staff_skip_test(deploy_grafana_dashboard "/usr/bin/python3 not found (Debian python3)")
endif()

# The shipped daemon configurations (container, Kubernetes) load with the daemon's own loader.
staff_add_test(deploy_tests SOURCES DeployConfigs_test.cpp DEPS staff::config LABELS deploy)

# systemd unit: systemd-analyze verify and the offline security rating (skips without systemd).
set(_staffd_binary "")
if(TARGET staffd)
  set(_staffd_binary $<TARGET_FILE:staffd>)
endif()
add_test(NAME deploy_systemd_unit
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_systemd_unit.sh ${_deploy}/systemd/staffd.service ${_staffd_binary})
set_tests_properties(deploy_systemd_unit PROPERTIES SKIP_RETURN_CODE 77 LABELS deploy)

if(STAFF_DEBIAN_PYTHON3)
  # Kubernetes manifests (python3-yaml; skips without it) and the Dockerfile (no Docker needed).
  add_test(NAME deploy_kubernetes
           COMMAND ${CMAKE_COMMAND} -E env STAFF_PYTHON_DIR=${PROJECT_BINARY_DIR}/python
                   ${STAFF_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_kubernetes.py)
  set(_container_binaries $<TARGET_FILE:staff> $<TARGET_FILE:staff-net>)
  if(TARGET staffd)
    list(APPEND _container_binaries $<TARGET_FILE:staffd>)
  endif()
  add_test(NAME deploy_container
           COMMAND ${STAFF_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_container.py ${_container_binaries})
  set_tests_properties(deploy_kubernetes deploy_container PROPERTIES SKIP_RETURN_CODE 77 LABELS deploy)
else()
  staff_skip_test(deploy_kubernetes "/usr/bin/python3 not found")
  staff_skip_test(deploy_container "/usr/bin/python3 not found")
endif()

# The reprocessing Job's step (deploy/kubernetes/reprocess-day.sh) on the demo's sample stream cut
# into one-minute files: every sample once, equal to one run over the whole stream.
if(STAFF_DEBIAN_PYTHON3)
  add_test(NAME deploy_reprocess_day
           COMMAND ${STAFF_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_reprocess_day.py $<TARGET_FILE:staff>
                   $<TARGET_FILE:staff_make_sample_stream> ${CMAKE_CURRENT_BINARY_DIR}/reprocess_day)
  set_tests_properties(deploy_reprocess_day PROPERTIES LABELS deploy TIMEOUT 600)
else()
  staff_skip_test(deploy_reprocess_day "/usr/bin/python3 not found")
endif()

# README command 1's demo (deploy/demo.py): staff sim -> staffd (live, loopback) -> staff replay
# faster than real time -> staff_quicklook PNG; exit 0 only when every sample is published once,
# the gap is reported with its missing samples and the waves and B_perp match the truth.
if(STAFF_DEBIAN_PYTHON3 AND TARGET staffd)
  add_test(NAME demo COMMAND ${STAFF_DEBIAN_PYTHON3} ${PROJECT_SOURCE_DIR}/deploy/demo.py
                             --build ${PROJECT_BINARY_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/demo)
  set_tests_properties(demo PROPERTIES LABELS "deploy;demo" TIMEOUT 240 PASS_REGULAR_EXPRESSION "demo: OK")
else()
  staff_skip_test(demo "/usr/bin/python3 or the staffd target missing")
endif()

# cmake --install into a DESTDIR: FHS places, the installed unit's paths, systemd-analyze verify
# --root on it, the installed programs and Python modules (check_install.sh). Needs the whole build.
if(TARGET staffd)
  add_test(NAME deploy_install COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh ${PROJECT_BINARY_DIR}
                                       ${STAFF_INSTALL_CONFDIR})
  set_tests_properties(deploy_install PROPERTIES LABELS deploy TIMEOUT 120)
endif()
