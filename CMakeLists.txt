# Thin CTest driver: `cmake -S . -B build && ctest --test-dir build` runs the pytest suite,
# the MPI tests and the demos, with the venv made by docker/install.sh.
cmake_minimum_required(VERSION 3.18)
project(fem_ribbon NONE)
enable_testing()
set(FEM_RIBBON_PYTHON "${CMAKE_SOURCE_DIR}/.venv/bin/python" CACHE FILEPATH "venv python")
set(env "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
add_test(NAME unit COMMAND ${FEM_RIBBON_PYTHON} -m pytest tests -m "not mpi" --ignore=tests/test_demos.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
add_test(NAME mpi COMMAND ${FEM_RIBBON_PYTHON} -m pytest tests -m mpi
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
add_test(NAME demos COMMAND ${FEM_RIBBON_PYTHON} -m pytest tests/test_demos.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(unit mpi demos PROPERTIES ENVIRONMENT "${env}")
