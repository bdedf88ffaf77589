# firmware/service/: what the board's Debian package installs besides the
# binaries (docs/service.md): the systemd unit, its pre-start check, the
# service's user, the IMU's udev rule, an example site configuration (the
# package's only conffile) and the Debian docs lintian asks for. The CPack
# settings are in the top-level CMakeLists.txt (CPack must come last there).
#
# Paths: the package's prefix is /usr (CPACK_PACKAGING_INSTALL_PREFIX); the
# unit and the udev rule go to /lib, where Debian 12's packages put them.
include(GNUInstallDirs)

install(TARGETS rigidlift-fw rigidlift-inspect rigidlift-gcs rigidlift-keygen RUNTIME DESTINATION bin
        COMPONENT firmware)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/board/ DESTINATION share/rigidlift/board
        COMPONENT firmware FILES_MATCHING PATTERN "*.toml")
install(FILES rigidlift.service DESTINATION /lib/systemd/system COMPONENT firmware)
install(FILES 60-rigidlift.rules DESTINATION /lib/udev/rules.d COMPONENT firmware)
install(FILES rigidlift.sysusers DESTINATION lib/sysusers.d RENAME rigidlift.conf
        COMPONENT firmware)
install(PROGRAMS rigidlift-prestart DESTINATION lib/rigidlift COMPONENT firmware)
install(FILES rigidlift.conf.example DESTINATION /etc/rigidlift COMPONENT firmware)

# Debian policy 12.7: each package's copyright and (compressed, -n for a
# reproducible file) changelog (a native package's: changelog.gz) under /usr/share/doc/PACKAGE.
configure_file(changelog.in ${CMAKE_CURRENT_BINARY_DIR}/changelog @ONLY)
add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz
    COMMAND gzip -9nkf ${CMAKE_CURRENT_BINARY_DIR}/changelog
    DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/changelog)
add_custom_target(rigidlift_debian_changelog ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz)
foreach(package_component rigidlift:firmware rigidlift-tests:tests)
  string(REPLACE ":" ";" pc ${package_component})
  list(GET pc 0 package)
  list(GET pc 1 component)
  install(FILES copyright ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz
          DESTINATION share/doc/${package} COMPONENT ${component})
endforeach()
install(FILES ${PROJECT_SOURCE_DIR}/docs/service.md DESTINATION share/doc/rigidlift
        COMPONENT firmware)

# Everything the two packages hold, for scripts/package to build before cpack
# (installing builds nothing: CMAKE_SKIP_INSTALL_ALL_DEPENDENCY). tests/ adds
# the on-target unit tests and their staged data.
add_custom_target(rigidlift_package_contents)
add_dependencies(rigidlift_package_contents rigidlift-fw rigidlift-inspect rigidlift-gcs rigidlift-keygen
                 rigidlift_debian_changelog)
