# cmake --install (docs/deployment.md, "Install"): every file in its FHS place under
# CMAKE_INSTALL_PREFIX (default /usr/local), the configuration in STAFF_INSTALL_CONFDIR (/etc/staff
# for the prefixes /usr and /usr/local), and the systemd unit with its paths rewritten to match.
#   bin/staffd, bin/staff, bin/staff-net, bin/staff-quicklook        the programs
#   CONFDIR/staffd.textproto, CONFDIR/transfer-functions/           configuration and (model) tables
#   share/staff/scenarios/                                           staff sim scenarios
#   share/staff/sensitivity/                                         the instrument's sensitivity curve
#   share/staff/python/                                              quicklook, CDF reader, staff/v1/*_pb2.py
#   share/doc/staff/                                                 README.md and docs/
#   lib/systemd/system/staffd.service                                the unit (systemd looks in
#                                                                    /usr/lib and /usr/local/lib)
#   share/staff/deploy/                                              Prometheus rules, Grafana dashboard
set(STAFF_INSTALL_DOCDIR ${CMAKE_INSTALL_DATAROOTDIR}/doc/staff)
set(STAFF_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/staff)
set(STAFF_INSTALL_PYTHONDIR ${STAFF_INSTALL_DATADIR}/python)
set(STAFF_INSTALL_UNITDIR lib/systemd/system)

install(TARGETS staffd staff staff-net RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES config/staffd.textproto DESTINATION ${STAFF_INSTALL_CONFDIR})
install(DIRECTORY config/transfer-functions DESTINATION ${STAFF_INSTALL_CONFDIR})
install(DIRECTORY config/scenarios DESTINATION ${STAFF_INSTALL_DATADIR})
# The sensitivity curve of the quicklook's and the monitors' noise floor (docs/science-monitors.md).
install(DIRECTORY config/sensitivity DESTINATION ${STAFF_INSTALL_DATADIR})

file(GLOB _staff_docs ${PROJECT_SOURCE_DIR}/docs/*.md ${PROJECT_SOURCE_DIR}/docs/*.png)
install(FILES README.md ${_staff_docs} DESTINATION ${STAFF_INSTALL_DOCDIR})

install(FILES services/quicklook/staff_quicklook.py services/products/staff_cdf.py
        DESTINATION ${STAFF_INSTALL_PYTHONDIR})
install(DIRECTORY services/quicklook/staffql DESTINATION ${STAFF_INSTALL_PYTHONDIR}
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY ${PROJECT_BINARY_DIR}/python/staff DESTINATION ${STAFF_INSTALL_PYTHONDIR}
        FILES_MATCHING PATTERN "*_pb2.py")
install(FILES deploy/prometheus/alerts.yml deploy/prometheus/prometheus.yml
        DESTINATION ${STAFF_INSTALL_DATADIR}/deploy/prometheus)
install(DIRECTORY deploy/grafana/ DESTINATION ${STAFF_INSTALL_DATADIR}/deploy/grafana)

# The unit of deploy/systemd names the /usr/local layout, the quicklook wrapper a placeholder: both
# are rewritten at install time (cmake/InstallRewrite.cmake), so that `cmake --install --prefix P`
# installs a unit whose ExecStart, --config and Documentation= paths are those of this install.
install(CODE "set(STAFF_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")
  set(STAFF_WORK_DIR \"${PROJECT_BINARY_DIR}/install\")
  set(STAFF_BINDIR \"${CMAKE_INSTALL_BINDIR}\")
  set(STAFF_DOCDIR \"${STAFF_INSTALL_DOCDIR}\")
  set(STAFF_PYTHONDIR \"${STAFF_INSTALL_PYTHONDIR}\")
  set(STAFF_UNITDIR \"${STAFF_INSTALL_UNITDIR}\")
  set(STAFF_CONFDIR \"${STAFF_INSTALL_CONFDIR}\")
  include(\"${PROJECT_SOURCE_DIR}/cmake/InstallRewrite.cmake\")")
