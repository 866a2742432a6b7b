# Lockstep numbers beside two busy loops, every vendor pairing, three rounds (label stress, not in
# ./hil test: about 3 min of a loaded machine). Each run takes a free DDS domain from the launcher.
if(TARGET hil-launch)
  add_test(NAME stress_lockstep_under_load
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lockstep_under_load.sh $<TARGET_FILE:hil-launch>
                   ${CMAKE_SOURCE_DIR}/tests/supervisor/scenarios/tools-spider4-rise.yaml 3)
  set_tests_properties(stress_lockstep_under_load PROPERTIES LABELS "stress" TIMEOUT 1800 RUN_SERIAL TRUE)
endif()
