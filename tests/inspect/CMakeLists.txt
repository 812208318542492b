# Covering-tour references and IRIS files (issue 10).
xd_add_test(inspect_tour_test
  SOURCES tour_reference_test.cc
  LIBS xd_inspect LABELS "inspect;drone")
