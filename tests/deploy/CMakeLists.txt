# Deployment files (deploy/transport, deploy/rt) tested as users meet them: rendered, loaded by
# the bench's own processes, and made to discover across network namespaces that stand in for
# hosts. Tests labelled deploy_netns create and delete their own namespaces (root, iproute2,
# nftables) and must not share the machine with other namespace tests: RUN_SERIAL.
set(HIL_DEPLOY_DIR ${PROJECT_SOURCE_DIR}/deploy)
set(HIL_RENDER ${HIL_DEPLOY_DIR}/transport/render.sh)

add_test(NAME deploy_render_errors
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render_errors.sh ${HIL_RENDER})
set_tests_properties(deploy_render_errors PROPERTIES LABELS "deploy" TIMEOUT 60)

add_test(NAME deploy_check_target
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_target_test.sh ${HIL_DEPLOY_DIR}/rt/check-target.sh)
# cyclictest at SCHED_FIFO on a shared 2-core machine: not alongside timing-sensitive tests.
set_tests_properties(deploy_check_target PROPERTIES LABELS "deploy" TIMEOUT 90 RUN_SERIAL TRUE)

# Starts what the unit starts (SCHED_FIFO, mlockall, CPU pinning) in its own namespace; needs the
# controller binary (a build without DDS has none, and no unit to check).
if(TARGET hil-controller)
  add_test(NAME deploy_systemd_unit
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/systemd_unit_test.sh ${HIL_DEPLOY_DIR}/rt ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE:hil-controller>)
  set_tests_properties(deploy_systemd_unit PROPERTIES LABELS "deploy;deploy_netns" TIMEOUT 60 RUN_SERIAL TRUE)
endif()

if(TARGET hil_dds_probe AND TARGET hil-plant)
  set(probe $<TARGET_FILE:hil_dds_probe>)
  set(plant $<TARGET_FILE:hil-plant>)
  # One /24 under 10.201.0.0/16 and one DDS domain in 95-101 per test (at most 101: see tests/CMakeLists.txt).
  set(subnet 1)
  set(domain 95)
  foreach(layout multicast unicast mixed discovery-server)
    add_test(NAME deploy_netns_${layout}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/discovery_netns.sh ${layout} ${subnet} ${domain}
                     ${HIL_RENDER} ${probe} ${plant})
    set_tests_properties(deploy_netns_${layout} PROPERTIES LABELS "deploy;deploy_netns" TIMEOUT 120 RUN_SERIAL TRUE)
    math(EXPR subnet "${subnet} + 1")
    math(EXPR domain "${domain} + 1")
  endforeach()
  add_test(NAME deploy_netns_shm
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shm_single_host.sh ${subnet} 100 ${HIL_RENDER} ${probe} ${plant})
  set_tests_properties(deploy_netns_shm PROPERTIES LABELS "deploy;deploy_netns" TIMEOUT 120 RUN_SERIAL TRUE)
endif()

# The controller on its own host (namespace) against a plant elsewhere, lockstep and real time,
# with packet loss on the target's link (two_hosts_run.sh).
if(TARGET hil-launch AND TARGET hil-plant AND TARGET hil-controller)
  add_test(NAME deploy_netns_two_hosts
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/two_hosts_run.sh 20 99 ${HIL_RENDER} $<TARGET_FILE:hil-launch>
                   ${CMAKE_CURRENT_SOURCE_DIR}/scenarios)
  set_tests_properties(deploy_netns_two_hosts PROPERTIES LABELS "deploy;deploy_netns" TIMEOUT 400 RUN_SERIAL TRUE)
endif()
