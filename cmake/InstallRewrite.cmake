# Part of `cmake --install` (cmake/Install.cmake): writes the systemd unit and the staff-quicklook
# wrapper with the paths of this install (CMAKE_INSTALL_PREFIX as given to cmake --install), then
# installs them (DESTDIR and the install manifest apply).
set(_bindir "${CMAKE_INSTALL_PREFIX}/${STAFF_BINDIR}")
set(_docdir "${CMAKE_INSTALL_PREFIX}/${STAFF_DOCDIR}")
set(_pydir "${CMAKE_INSTALL_PREFIX}/${STAFF_PYTHONDIR}")

file(READ "${STAFF_SOURCE_DIR}/deploy/systemd/staffd.service" _unit)
string(REPLACE "/usr/local/bin/" "${_bindir}/" _unit "${_unit}")
string(REPLACE "/usr/local/share/doc/staff/" "${_docdir}/" _unit "${_unit}")
string(REPLACE "/etc/staff/" "${STAFF_CONFDIR}/" _unit "${_unit}")
file(WRITE "${STAFF_WORK_DIR}/staffd.service" "${_unit}")
file(INSTALL DESTINATION "${CMAKE_INSTALL_PREFIX}/${STAFF_UNITDIR}" TYPE FILE
     FILES "${STAFF_WORK_DIR}/staffd.service")

file(READ "${STAFF_SOURCE_DIR}/deploy/install/staff-quicklook.in" _wrapper)
string(REPLACE "@STAFF_PYTHON_DIR@" "${_pydir}" _wrapper "${_wrapper}")
file(WRITE "${STAFF_WORK_DIR}/staff-quicklook" "${_wrapper}")
file(INSTALL DESTINATION "${_bindir}" TYPE PROGRAM FILES "${STAFF_WORK_DIR}/staff-quicklook")
