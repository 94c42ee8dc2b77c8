cmake_minimum_required(VERSION 3.18...3.31)
project(telesar LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# The Python module (off for the tests' C++ programs alone, tests/cpp_programs.py).
option(TELESAR_PYTHON "Build the Python module telesar._core" ON)
if(TELESAR_PYTHON)
  find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
else()
  find_package(Python REQUIRED COMPONENTS Interpreter)
endif()

# Eigen 3.4: the cmeel-eigen wheel (a build requirement), else a system Eigen.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(CMEEL_PREFIX)
  list(APPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Warnings on for every target; errors with -DTELESAR_WERROR=ON (CI).
option(TELESAR_WERROR "Treat compiler warnings as errors" OFF)
# No fused multiply-adds the source does not write (aarch64 has them by default): the same
# arithmetic on every machine, and the C++ loops' numbers the Python loops' bit for bit.
function(telesar_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -ffp-contract=off
    $<$<BOOL:${TELESAR_WERROR}>:-Werror>)
endfunction()

# ccache where present: a rebuild of unchanged sources in the same build tree is a cache hit.
find_program(TELESAR_CCACHE ccache)
if(TELESAR_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${TELESAR_CCACHE}")
endif()

# Unity builds: each library compiled as a few translation units of BATCH sources, so that Eigen's
# and pybind11's headers and templates are parsed and instantiated once a unit, not once a file
# (half the compile time: docs/benchmarks.md, "The build"). Off (-DTELESAR_UNITY=OFF) for a quick
# rebuild of one file while developing.
option(TELESAR_UNITY "Compile each library in a few unity batches" ON)
function(telesar_unity target batch)
  if(TELESAR_UNITY)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${batch})
  endif()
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
  cpp/src/gravity_compensation.cpp
  cpp/src/control_tick.cpp
  cpp/src/protocol/cia402.cpp
  cpp/src/protocol/damiao.cpp
  cpp/src/master_stream.cpp
  cpp/src/bilateral_link.cpp
  cpp/src/link_channel.cpp
  cpp/src/passivity.cpp
  cpp/src/passive_reference.cpp
  cpp/src/wave.cpp
  cpp/src/bilateral_side.cpp)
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
telesar_unity(telesar_core 14)

# The real-time CAN host (telesar/host) on the core: the ports (SocketCAN, socketpairs, UDP),
# the drives' frames, the tick, its thread. The core holds no thread and no socket.
find_package(Threads REQUIRED)
add_library(telesar_host STATIC cpp/src/host/can_port.cpp cpp/src/host/datagram_port.cpp cpp/src/host/drive_protocol.cpp cpp/src/host/host_config.cpp
  cpp/src/host/can_host.cpp cpp/src/host/can_host_frames.cpp cpp/src/host/can_host_thread.cpp
  cpp/src/host/host_teleop.cpp)
target_link_libraries(telesar_host PUBLIC telesar_core Threads::Threads)
telesar_warnings(telesar_host)
telesar_unity(telesar_host 7)

# cpp/sim: the C++ closed loops on MuJoCo, reaching it by function pointers (no MuJoCo headers, no
# Python): Fig. 5's hand, the sensor model, the teleop, bilateral and live loops.
add_library(telesar_sim STATIC cpp/sim/pushing_hand.cpp cpp/sim/mujoco_rollout.cpp cpp/sim/sensor_model.cpp
  cpp/sim/teleop_rollout.cpp cpp/sim/bilateral_rollout.cpp cpp/sim/simulated_operator.cpp
  cpp/sim/live_run.cpp)
target_include_directories(telesar_sim PUBLIC cpp/sim)
target_link_libraries(telesar_sim PUBLIC telesar_core)
telesar_warnings(telesar_sim)
telesar_unity(telesar_sim 4)

# The Python module telesar._core: the bindings, one file a topic.
if(TELESAR_PYTHON)
  find_package(pybind11 CONFIG REQUIRED)
  python_add_library(_core MODULE WITH_SOABI cpp/bindings/core.cpp cpp/bindings/bind_control.cpp
    cpp/bindings/bind_safety.cpp cpp/bindings/bind_tick.cpp cpp/bindings/bind_protocol.cpp cpp/bindings/bind_master.cpp cpp/bindings/bind_link.cpp cpp/bindings/bind_sim.cpp
    cpp/bindings/bind_teleop.cpp cpp/bindings/bind_bilateral.cpp cpp/bindings/bind_host.cpp cpp/bindings/bind_live.cpp)
  target_link_libraries(_core PRIVATE telesar_sim telesar_host pybind11::headers)
  # Only PyInit__core exported: smaller, and no clash with another module's inline symbols.
  set_target_properties(_core PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  telesar_warnings(_core)
  telesar_unity(_core 5)
  install(TARGETS _core DESTINATION telesar)
endif()

# The programs `telesar bench` and `telesar hw bench` run (no Python): shipped in the wheel.
option(TELESAR_BUILD_BENCHMARKS "Build the benchmark programs telesar_bench, telesar_timer_floor, telesar_host_alloc" OFF)
if(TELESAR_BUILD_BENCHMARKS)
  add_executable(telesar_bench cpp/bench/telesar_bench.cpp)
  target_link_libraries(telesar_bench PRIVATE telesar_core)
  # The timer floor: a bare periodic loop, the reference of `telesar hw bench`.
  add_executable(telesar_timer_floor cpp/bench/timer_floor.cpp)
  target_link_libraries(telesar_timer_floor PRIVATE pthread)
  # The C++ host's tick over a socketpair, heap allocations counted (`telesar hw bench`, tests).
  add_executable(telesar_host_alloc cpp/bench/host_alloc.cpp)
  target_link_libraries(telesar_host_alloc PRIVATE telesar_host)
  set(TELESAR_BENCHMARKS telesar_bench telesar_timer_floor telesar_host_alloc)
  foreach(target ${TELESAR_BENCHMARKS})
    telesar_warnings(${target})
  endforeach()
  if(SKBUILD)
    install(TARGETS ${TELESAR_BENCHMARKS} DESTINATION telesar/bin)
  endif()
endif()

# The tests' C++ programs, built by the tests (tests/cpp_programs.py), never installed: the
# control, teleop and bilateral ticks' allocations, the core's argument checks.
option(TELESAR_BUILD_TESTS "Build the C++ test programs" OFF)
if(TELESAR_BUILD_TESTS)
  add_executable(telesar_core_alloc tests/cpp/no_alloc.cpp)
  add_executable(telesar_teleop_alloc tests/cpp/teleop_no_alloc.cpp)
  target_link_libraries(telesar_core_alloc PRIVATE telesar_core)
  target_link_libraries(telesar_teleop_alloc PRIVATE telesar_core)
  # The bilateral loop's ticks on stand-in plants (no MuJoCo): cpp/sim's sources with it.
  add_executable(telesar_bilateral_alloc tests/cpp/bilateral_no_alloc.cpp)
  target_link_libraries(telesar_bilateral_alloc PRIVATE telesar_sim)
  # A copy of the core with its argument checks armed (-DTELESAR_CHECKS).
  add_library(telesar_core_checked STATIC cpp/src/model.cpp cpp/src/kinematics.cpp cpp/src/jacobian.cpp
    cpp/src/rnea.cpp cpp/src/crba.cpp cpp/src/damped_inverse.cpp cpp/src/momentum_observer.cpp
    cpp/src/wrist_sensor.cpp cpp/src/impedance.cpp cpp/src/safety.cpp)
  target_include_directories(telesar_core_checked PUBLIC cpp/include)
  target_link_libraries(telesar_core_checked PUBLIC Eigen3::Eigen)
  target_compile_definitions(telesar_core_checked PUBLIC TELESAR_CHECKS)
  telesar_unity(telesar_core_checked 10)
  add_executable(telesar_core_checks tests/cpp/core_checks.cpp)
  target_link_libraries(telesar_core_checks PRIVATE telesar_core_checked)
  foreach(target telesar_core_alloc telesar_teleop_alloc telesar_bilateral_alloc telesar_core_checked
      telesar_core_checks)
    telesar_warnings(${target})
  endforeach()
endif()

# Headers, static core and benchmark sources in the wheel: C++ programs (and the
# Pinocchio comparison that `telesar bench` compiles) link the same core.
if(SKBUILD)
  install(TARGETS telesar_core telesar_host ARCHIVE DESTINATION telesar/lib)
  install(DIRECTORY cpp/include/telesar DESTINATION telesar/include)
  install(DIRECTORY cpp/bench/ DESTINATION telesar/bench_src)
endif()
