# tests of drn::planning
drn_add_test(test_planning
  SOURCES
    test_noise_and_environment.cpp
    test_fisher_information.cpp
    test_criterion_closed_forms.cpp
    test_optimal_geometry.cpp
    test_planner_constraints.cpp
    test_planner_degenerate.cpp
    test_planner_blind_plateau.cpp
  LIBS drn::planning drn::data)
