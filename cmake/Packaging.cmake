# Install rules and the Debian package (CPack DEB) of armctl: armctld as a systemd service.
# Included from the top-level CMakeLists.txt after the targets are defined.
#
#   cmake -S . -B build-pkg && cmake --build build-pkg -j2 && (cd build-pkg && cpack -G DEB)
#     -> build-pkg/armctl_<version>_amd64.deb
#
# Layout (prefix /usr, the default here: this is a system daemon):
#   /usr/sbin/armctld, /usr/bin/armctl                     the programs
#   /lib/systemd/system/armctld.service                    the unit (systemd/armctld.service)
#   /usr/share/armctl/systemd/armctld.service.d/*.conf     drop-ins to link into /etc (bench,
#                                                          CPU isolation); not active by default
#   /usr/lib/sysusers.d/armctl.conf                        user and group armctl, in iocard
#   /usr/lib/tmpfiles.d/armctl.conf                        /dev/cpu_dma_latency for group armctl
#   /etc/armctl/rig.yaml, /etc/armctl/bench.yaml           conffiles; bench.yaml is generated
#                                                          from config/sim.yaml at build time
#   /usr/share/armctl/sim.yaml                             the bench config for offline runs
#   /usr/share/armctl/bench-realistic.yaml                 the same with plant.unmodeled's preset
#   /usr/share/doc/armctl/                                 service.md, README.md, copyright
#   /usr/share/man/man1/armctl.1.gz, man8/armctld.8.gz
include_guard(GLOBAL)

# `cmake --install` follows CMAKE_INSTALL_PREFIX (default here /usr: a system daemon); the
# Debian package is always laid out under /usr, whatever the build directory's prefix.
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(CMAKE_INSTALL_PREFIX /usr CACHE PATH "Install prefix (a system daemon: /usr)" FORCE)
endif()
include(GNUInstallDirs)

set(ARMCTL_DEB_MAINTAINER "armctl maintainers <maintainers@users.noreply.armctl.example>"
  CACHE STRING "Maintainer field of the Debian package")

# Fixed system paths: the unit and the configuration belong to the machine, not to a prefix.
# Debian 12 keeps units in /lib/systemd/system (the move to /usr/lib comes with Debian 13).
set(ARMCTL_SYSTEMD_UNITDIR /lib/systemd/system CACHE PATH "systemd system unit directory")
set(ARMCTL_CONFDIR /etc/armctl)
set(ARMCTL_DATADIR ${CMAKE_INSTALL_DATADIR}/armctl)

set(_armctl_gen ${CMAKE_CURRENT_BINARY_DIR}/packaging)
file(MAKE_DIRECTORY ${_armctl_gen})

# /etc/armctl/bench.yaml: config/sim.yaml with the service's paths (regenerated when either
# file changes; the script fails if sim.yaml no longer has the lines it edits).
add_custom_command(
  OUTPUT ${_armctl_gen}/bench.yaml
  COMMAND ${CMAKE_COMMAND} -DIN=${PROJECT_SOURCE_DIR}/config/sim.yaml
    -DOUT=${_armctl_gen}/bench.yaml -P ${PROJECT_SOURCE_DIR}/cmake/armctl-bench-config.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/config/sim.yaml
    ${PROJECT_SOURCE_DIR}/cmake/armctl-bench-config.cmake
  COMMENT "Generating the bench config for the service (bench.yaml)"
  VERBATIM)

# Debian wants man pages and the changelog compressed with gzip -9n (no name, no time stamp).
find_program(ARMCTL_GZIP gzip)
string(TIMESTAMP _armctl_now "%s" UTC)
set(_armctl_date_epoch ${_armctl_now})
if(DEFINED ENV{SOURCE_DATE_EPOCH})
  set(_armctl_date_epoch $ENV{SOURCE_DATE_EPOCH})
else()
  find_package(Git QUIET)
  if(Git_FOUND)
    execute_process(COMMAND ${GIT_EXECUTABLE} log -1 --format=%ct
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _armctl_git_epoch
      OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _armctl_git_rc)
    if(_armctl_git_rc EQUAL 0 AND _armctl_git_epoch MATCHES "^[0-9]+$")
      set(_armctl_date_epoch ${_armctl_git_epoch})
    endif()
  endif()
endif()
set(_armctl_saved_sde "$ENV{SOURCE_DATE_EPOCH}")
set(ENV{SOURCE_DATE_EPOCH} ${_armctl_date_epoch})
string(TIMESTAMP ARMCTL_DEB_DATE "%a, %d %b %Y %H:%M:%S +0000" UTC)
set(ENV{SOURCE_DATE_EPOCH} "${_armctl_saved_sde}")
set(ARMCTL_DEB_VERSION ${PROJECT_VERSION})
configure_file(${PROJECT_SOURCE_DIR}/cmake/debian/changelog.in ${_armctl_gen}/changelog @ONLY)

set(_armctl_gz_outputs ${_armctl_gen}/bench.yaml)
set(_armctl_man1 ${PROJECT_SOURCE_DIR}/docs/man/armctl.1)
set(_armctl_man8 ${PROJECT_SOURCE_DIR}/docs/man/armctld.8)
set(_armctl_man1_comedi ${PROJECT_SOURCE_DIR}/docs/man/armctl-comedi.1)
if(ARMCTL_GZIP)
  foreach(_f armctl.1 armctl-comedi.1 armctld.8 changelog)
    if(_f STREQUAL "changelog")
      set(_src ${_armctl_gen}/changelog)
    else()
      set(_src ${PROJECT_SOURCE_DIR}/docs/man/${_f})
    endif()
    add_custom_command(OUTPUT ${_armctl_gen}/${_f}.gz
      COMMAND ${ARMCTL_GZIP} -9n -c ${_src} > ${_armctl_gen}/${_f}.gz
      DEPENDS ${_src} VERBATIM)
    list(APPEND _armctl_gz_outputs ${_armctl_gen}/${_f}.gz)
  endforeach()
  set(_armctl_man1 ${_armctl_gen}/armctl.1.gz)
  set(_armctl_man1_comedi ${_armctl_gen}/armctl-comedi.1.gz)
  set(_armctl_man8 ${_armctl_gen}/armctld.8.gz)
  set(_armctl_changelog ${_armctl_gen}/changelog.gz)
else()
  set(_armctl_changelog ${_armctl_gen}/changelog)
endif()
add_custom_target(armctl_packaging_files ALL DEPENDS ${_armctl_gz_outputs})

# --- install rules --------------------------------------------------------------------------
if(TARGET armctld)
  install(TARGETS armctld RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
endif()
install(TARGETS armctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET armctl-comedi)
  # Wiring and counts-per-revolution checks on the rig (cmake/Comedi.cmake).
  install(TARGETS armctl-comedi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES ${_armctl_man1_comedi} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endif()
# Bind now: no lazy PLT resolution (a dynamic-linker lookup) the first time the loop calls a
# library function; with relro, the GOT is read-only after start-up.
foreach(_t armctld armctl armctl-comedi)
  if(TARGET ${_t})
    target_link_options(${_t} PRIVATE LINKER:-z,relro LINKER:-z,now)
  endif()
endforeach()

# The unit names /usr/sbin/armctld; the path is fixed at install time, when CMAKE_INSTALL_PREFIX
# is the one in force (/usr under CPack, whatever --prefix says under `cmake --install`).
install(CODE "
  file(READ \"${PROJECT_SOURCE_DIR}/systemd/armctld.service\" unit)
  string(REPLACE \"/usr/sbin/armctld\" \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SBINDIR}/armctld\"
    unit \"\${unit}\")
  set(dest \"\$ENV{DESTDIR}${ARMCTL_SYSTEMD_UNITDIR}\")
  message(STATUS \"Installing: \${dest}/armctld.service\")
  file(MAKE_DIRECTORY \"\${dest}\")
  file(WRITE \"\${dest}/armctld.service\" \"\${unit}\")
  list(APPEND CMAKE_ABSOLUTE_DESTINATION_FILES \"${ARMCTL_SYSTEMD_UNITDIR}/armctld.service\")
")
install(FILES ${PROJECT_SOURCE_DIR}/systemd/armctld.service.d/bench.conf
  ${PROJECT_SOURCE_DIR}/systemd/armctld.service.d/cpu-isolation.conf
  DESTINATION ${ARMCTL_DATADIR}/systemd/armctld.service.d)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/armctl.sysusers
  DESTINATION lib/sysusers.d RENAME armctl.conf)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/armctl.tmpfiles
  DESTINATION lib/tmpfiles.d RENAME armctl.conf)

install(FILES ${PROJECT_SOURCE_DIR}/config/rig.yaml ${_armctl_gen}/bench.yaml
  DESTINATION ${ARMCTL_CONFDIR})
install(FILES ${PROJECT_SOURCE_DIR}/config/sim.yaml ${PROJECT_SOURCE_DIR}/config/bench-realistic.yaml
        DESTINATION ${ARMCTL_DATADIR})
# armctl scope's page (its charting library is Debian's libjs-dygraphs, a dependency).
install(FILES ${PROJECT_SOURCE_DIR}/share/scope/index.html
  ${PROJECT_SOURCE_DIR}/share/scope/scope.js ${PROJECT_SOURCE_DIR}/share/scope/scope.css
  DESTINATION ${ARMCTL_DATADIR}/scope)

install(FILES ${PROJECT_SOURCE_DIR}/docs/service.md ${PROJECT_SOURCE_DIR}/README.md
  ${PROJECT_SOURCE_DIR}/cmake/debian/copyright ${_armctl_changelog}
  DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${_armctl_man1} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${_armctl_man8} DESTINATION ${CMAKE_INSTALL_MANDIR}/man8)

# --- the Debian package ---------------------------------------------------------------------
file(WRITE ${_armctl_gen}/conffiles
  "${ARMCTL_CONFDIR}/rig.yaml\n${ARMCTL_CONFDIR}/bench.yaml\n")
foreach(_s postinst prerm postrm)
  file(COPY ${PROJECT_SOURCE_DIR}/cmake/debian/${_s} DESTINATION ${_armctl_gen}
    FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
    WORLD_READ WORLD_EXECUTE)
endforeach()

set(CPACK_PACKAGE_NAME armctl)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "armctl")
set(CPACK_PACKAGE_CONTACT "${ARMCTL_DEB_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "real-time controller for a two-link robot arm")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "armctld runs the arm's 1 kHz control loop (SCHED_FIFO, locked memory) on a
Sensoray 626 through Comedi or on a simulated arm, as the systemd service
armctld.service: notify readiness, watchdog, live configuration reload, outputs
zeroed after every stop. armctl is its command-line client (status, start,
stop, clear-fault, reload) and runs offline simulations.")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${ARMCTL_DEB_MAINTAINER}")
# Libraries from dpkg-shlibdeps (libcpp-httplib0.11 among them; named here too, as the scope
# needs it); systemd for sysusers/tmpfiles in postinst; procps for the unit's /bin/kill
# (ExecReload); libjs-dygraphs for armctl scope's charts (/usr/share/javascript/dygraphs).
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd, procps, libjs-dygraphs, libcpp-httplib0.11")
if(NOT TARGET armctl_hal_comedi)
  # Built without the Comedi backend: the rig needs it, the bench does not.
  set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libcomedi0")
endif()
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "rt-tests")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${_armctl_gen}/conffiles ${_armctl_gen}/postinst ${_armctl_gen}/prerm ${_armctl_gen}/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES TRUE)
set(CPACK_INSTALL_DEFAULT_DIRECTORY_PERMISSIONS
  OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
if(NOT CPACK_GENERATOR)
  set(CPACK_GENERATOR DEB)
endif()
include(CPack)

# --- tests that need no container -----------------------------------------------------------
if(ARMCTL_BUILD_TESTS AND TARGET armctld)
  # enable_testing() comes later in the top-level file; calling it here is harmless and makes
  # these add_test() count (as in cmake/Comedi.cmake).
  enable_testing()
  # --file-only: the files are for the rig PC, where the package creates group armctl; the
  # build host need not have it.
  add_test(NAME package_bench_config
    COMMAND armctld --check-config ${_armctl_gen}/bench.yaml --file-only)
  add_test(NAME package_rig_config
    COMMAND armctld --check-config ${PROJECT_SOURCE_DIR}/config/rig.yaml --file-only)
  set_tests_properties(package_bench_config package_rig_config PROPERTIES LABELS package)
  # The unit's hardening, offline: exposure must stay at or below 4.0 ("OK"). The full check,
  # on the installed unit under a booted systemd, is tests/systemd/e2e-nspawn.sh.
  find_program(ARMCTL_SYSTEMD_ANALYZE systemd-analyze)
  if(ARMCTL_SYSTEMD_ANALYZE)
    add_test(NAME package_unit_security
      COMMAND ${ARMCTL_SYSTEMD_ANALYZE} security --offline=true --threshold=40 --no-pager
        ${PROJECT_SOURCE_DIR}/systemd/armctld.service)
    set_tests_properties(package_unit_security PROPERTIES LABELS package)
  endif()
endif()
