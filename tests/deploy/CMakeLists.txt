# The containers of deploy/ (Dockerfile, docker-compose.yml, build-images.sh) with a real
# Docker daemon: tests/deploy/compose.sh builds the images and runs the compose deployment
# through kills, a learner restart and a network cut. It reports Skipped (exit 77, with a
# loud line in its output) where no daemon answers `docker info`. Its own images and
# containers: it runs serially (a second run beside it, e.g. from another checkout, works but
# builds the image again). Measured on a shared 2-core machine: about 21 minutes from
# nothing (debootstrap and the compile), 6.5 after a source change, 2.3 with the image cached.
add_test(NAME Deploy.compose COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/compose.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(Deploy.compose PROPERTIES TIMEOUT 1800 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
                     LABELS deploy)
