hil_add_gtest(test_yaml_strict SOURCES test_strict.cpp LIBS hil_yaml LABELS unit)
