cmake_minimum_required(VERSION 3.18...3.31)
project(telesar LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Eigen 3.4: the cmeel-eigen wheel (a build requirement), else a system Eigen.
find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(CMEEL_PREFIX)
  list(APPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Warnings on for every target; errors with -DTELESAR_WERROR=ON (CI).
option(TELESAR_WERROR "Treat compiler warnings as errors" OFF)
function(telesar_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${TELESAR_WERROR}>:-Werror>)
endfunction()

# The core: no Python, no MuJoCo.
add_library(telesar_core STATIC
  cpp/src/model.cpp
  cpp/src/model_io.cpp
  cpp/src/kinematics.cpp
  cpp/src/jacobian.cpp
  cpp/src/rnea.cpp
  cpp/src/crba.cpp
  cpp/src/damped_inverse.cpp
  cpp/src/wrist_sensor.cpp
  cpp/src/momentum_observer.cpp
  cpp/src/impedance.cpp
  cpp/src/safety.cpp
  cpp/src/master_stream.cpp
  cpp/src/bilateral_link.cpp
  cpp/src/link_channel.cpp
  cpp/src/passivity.cpp
  cpp/src/passive_reference.cpp
  cpp/src/wave.cpp)
target_include_directories(telesar_core PUBLIC cpp/include)
target_link_libraries(telesar_core PUBLIC Eigen3::Eigen)
telesar_warnings(telesar_core)
# The free functions' argument checks (telesar/assert.hpp) in a Release core too; on in Debug anyway.
option(TELESAR_CHECKS "Arm the core's argument checks in every build type" OFF)
if(TELESAR_CHECKS)
  target_compile_definitions(telesar_core PUBLIC TELESAR_CHECKS)
endif()
# The teleoperation tick (telesar/teleop.hpp): swivel geometry, IK, estimator, mappings.
target_sources(telesar_core PRIVATE cpp/src/swivel.cpp cpp/src/swivel_ik.cpp cpp/src/swivel_estimator.cpp
  cpp/src/swivel_mapping.cpp cpp/src/teleop.cpp)
# What impedance control promises (the live loop's theory).
target_sources(telesar_core PRIVATE cpp/src/target_impedance.cpp)
# The real-time CAN host (telesar/host): frame I/O, the tick, its thread.
target_sources(telesar_core PRIVATE cpp/src/host/can_port.cpp cpp/src/host/host_config.cpp cpp/src/host/can_host.cpp
  cpp/src/host/host_teleop.cpp)

# The Python module telesar._core.
find_package(pybind11 CONFIG REQUIRED)
python_add_library(_core MODULE cpp/bindings/core.cpp cpp/bindings/bind_control.cpp
  cpp/bindings/bind_safety.cpp cpp/bindings/bind_master.cpp cpp/bindings/bind_link.cpp cpp/bindings/bind_sim.cpp cpp/sim/pushing_hand.cpp
  cpp/sim/mujoco_rollout.cpp cpp/sim/sensor_model.cpp WITH_SOABI)
# cpp/sim: the MuJoCo loop, reaching MuJoCo by function pointers (no MuJoCo headers).
target_include_directories(_core PRIVATE cpp/sim)
# The teleoperation tick's bindings and its C++ closed loop.
target_sources(_core PRIVATE cpp/bindings/bind_teleop.cpp cpp/sim/teleop_rollout.cpp)
# The bilateral closed loop in C++: both plants, both sides, the operator, the link.
target_sources(_core PRIVATE cpp/bindings/bind_bilateral.cpp cpp/sim/bilateral_rollout.cpp cpp/sim/bilateral_side.cpp
  cpp/sim/simulated_operator.cpp)
target_sources(_core PRIVATE cpp/bindings/bind_host.cpp)
# The live loop (telesar sim, the viewer): steered while it runs.
target_sources(_core PRIVATE cpp/bindings/bind_live.cpp cpp/sim/live_run.cpp)
target_link_libraries(_core PRIVATE telesar_core pybind11::headers)
telesar_warnings(_core)
install(TARGETS _core DESTINATION telesar)

# The C++ benchmark (no Python): telesar_bench MODEL; shipped in the wheel, run by `telesar bench`.
option(TELESAR_BUILD_BENCHMARKS "Build the C++ benchmark program telesar_bench" OFF)
if(TELESAR_BUILD_BENCHMARKS)
  add_executable(telesar_bench cpp/bench/telesar_bench.cpp)
  target_link_libraries(telesar_bench PRIVATE telesar_core)
  # The timer floor: a bare periodic loop, the reference of `telesar hw bench`.
  add_executable(telesar_timer_floor cpp/bench/timer_floor.cpp)
  target_link_libraries(telesar_timer_floor PRIVATE pthread)
  # The C++ host's tick over a socketpair, heap allocations counted (`telesar hw bench`, tests).
  add_executable(telesar_host_alloc tests/cpp/host_no_alloc.cpp)
  target_link_libraries(telesar_host_alloc PRIVATE telesar_core pthread)
  # The tests' programs: the control and teleop ticks' allocations, the core's argument checks
  # (a copy of the core with -DTELESAR_CHECKS).
  add_executable(telesar_core_alloc tests/cpp/no_alloc.cpp)
  add_executable(telesar_teleop_alloc tests/cpp/teleop_no_alloc.cpp)
  target_link_libraries(telesar_core_alloc PRIVATE telesar_core)
  target_link_libraries(telesar_teleop_alloc PRIVATE telesar_core)
  # The bilateral loop's ticks on stand-in plants (no MuJoCo): cpp/sim's sources with it.
  add_executable(telesar_bilateral_alloc tests/cpp/bilateral_no_alloc.cpp cpp/sim/bilateral_rollout.cpp
    cpp/sim/bilateral_side.cpp cpp/sim/simulated_operator.cpp cpp/sim/mujoco_rollout.cpp cpp/sim/sensor_model.cpp
    cpp/sim/pushing_hand.cpp)
  target_include_directories(telesar_bilateral_alloc PRIVATE cpp/sim)
  target_link_libraries(telesar_bilateral_alloc PRIVATE telesar_core)
  add_library(telesar_core_checked STATIC cpp/src/model.cpp cpp/src/kinematics.cpp cpp/src/jacobian.cpp
    cpp/src/rnea.cpp cpp/src/crba.cpp cpp/src/damped_inverse.cpp cpp/src/momentum_observer.cpp
    cpp/src/wrist_sensor.cpp cpp/src/impedance.cpp cpp/src/safety.cpp)
  target_include_directories(telesar_core_checked PUBLIC cpp/include)
  target_link_libraries(telesar_core_checked PUBLIC Eigen3::Eigen)
  target_compile_definitions(telesar_core_checked PUBLIC TELESAR_CHECKS)
  add_executable(telesar_core_checks tests/cpp/core_checks.cpp)
  target_link_libraries(telesar_core_checks PRIVATE telesar_core_checked)
  set(TELESAR_PROGRAMS telesar_bench telesar_timer_floor telesar_host_alloc telesar_core_alloc
    telesar_teleop_alloc telesar_bilateral_alloc telesar_core_checks)
  foreach(target ${TELESAR_PROGRAMS} telesar_core_checked)
    telesar_warnings(${target})
  endforeach()
  if(SKBUILD)
    install(TARGETS ${TELESAR_PROGRAMS} DESTINATION telesar/bin)
  endif()
endif()

# Headers, static core and benchmark sources in the wheel: C++ programs (and the
# Pinocchio comparison that `telesar bench` compiles) link the same core.
if(SKBUILD)
  install(TARGETS telesar_core ARCHIVE DESTINATION telesar/lib)
  install(DIRECTORY cpp/include/telesar DESTINATION telesar/include)
  install(DIRECTORY cpp/bench/ DESTINATION telesar/bench_src)
endif()
