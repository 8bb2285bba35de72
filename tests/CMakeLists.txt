# Catch2 v3 where it is found, else v2 (Debian 12's catch2 package).
find_package(Catch2 3 QUIET CONFIG)
if(NOT Catch2_FOUND)
  find_package(Catch2 2 REQUIRED CONFIG)
endif()
include(Catch)

set(RLPG_TEST_SOURCES
  test_assert.cpp
  test_version.cpp
  test_frame.cpp
  test_patches.cpp
  test_points.cpp
  test_state_index.cpp
  test_q_table.cpp
  test_sampler.cpp
  test_update.cpp
  test_guide.cpp
  test_refinement.cpp
  test_path_learner.cpp
  test_roulette.cpp
  test_share.cpp
  test_colour.cpp
  test_umbrella.cpp)

add_executable(rlpg-tests ${RLPG_TEST_SOURCES})
target_link_libraries(rlpg-tests PRIVATE rlpg::rlpg rlpg_project_options Catch2::Catch2WithMain)
target_compile_definitions(rlpg-tests PRIVATE
  $<$<VERSION_GREATER_EQUAL:${Catch2_VERSION},3>:RLPG_CATCH2_V3>)
find_package(Threads REQUIRED)
target_link_libraries(rlpg-tests PRIVATE Threads::Threads)
catch_discover_tests(rlpg-tests PROPERTIES LABELS unit)

# The default RLPG_ASSERT, as users get it: it aborts with its message.
add_executable(rlpg-default-assert death/default_assert.cpp)
target_link_libraries(rlpg-default-assert PRIVATE rlpg::rlpg)
add_test(NAME default-assert-aborts-with-its-message
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:rlpg-default-assert>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/death/check_abort.cmake)
set_tests_properties(default-assert-aborts-with-its-message PROPERTIES LABELS unit)
# What a release build does with a normal or direction off unit length.
add_executable(rlpg-release-checks death/release_checks.cpp)
target_link_libraries(rlpg-release-checks PRIVATE rlpg::rlpg)
add_test(NAME release-builds-renormalise-or-refuse COMMAND rlpg-release-checks)
set_tests_properties(release-builds-renormalise-or-refuse PROPERTIES LABELS unit)

# What must not compile: each target fails with its static_assert's message.
add_library(rlpg-compile-fail-sphere-guide OBJECT EXCLUDE_FROM_ALL compile_fail/sphere_guide.cpp)
target_link_libraries(rlpg-compile-fail-sphere-guide PRIVATE rlpg::rlpg)
add_test(NAME guide-refuses-sphere-patches
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target rlpg-compile-fail-sphere-guide)
set_tests_properties(guide-refuses-sphere-patches PROPERTIES
  PASS_REGULAR_EXPRESSION "Guide needs a hemisphere patch layout" LABELS unit)

# The prefetch hints survive the optimiser, where there is an instruction to look for (ELF
# assembly of GCC or Clang on x86-64 or AArch64 Linux, whose labels the check reads).
if(CMAKE_SYSTEM_NAME STREQUAL "Linux" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND
   CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64|aarch64|arm64")
  add_test(NAME prefetch-hints-survive-the-optimiser
    COMMAND ${CMAKE_COMMAND} -DCOMPILER=${CMAKE_CXX_COMPILER} "-DFLAGS=${CMAKE_CXX_FLAGS}"
            -DINCLUDE=${PROJECT_SOURCE_DIR}/include
            -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/prefetch_hints.cpp
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_prefetch.cmake)
  set_tests_properties(prefetch-hints-survive-the-optimiser PROPERTIES LABELS unit)
endif()

# The integration snippet of docs/integration.md, compiled as it stands and run.
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/integration_snippet.inc
  COMMAND ${CMAKE_COMMAND} -DINPUT=${PROJECT_SOURCE_DIR}/docs/integration.md
          -DSAME_AS=${PROJECT_SOURCE_DIR}/README.md
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/integration_snippet.inc
          -P ${CMAKE_CURRENT_SOURCE_DIR}/extract_snippet.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/docs/integration.md ${PROJECT_SOURCE_DIR}/README.md
          ${CMAKE_CURRENT_SOURCE_DIR}/extract_snippet.cmake)
add_executable(rlpg-integration-test integration_test.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/integration_snippet.inc)
target_include_directories(rlpg-integration-test PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(rlpg-integration-test PRIVATE rlpg::rlpg rlpg_project_options)
add_test(NAME integration-snippet COMMAND rlpg-integration-test)
set_tests_properties(integration-snippet PROPERTIES LABELS unit)

# Consumer projects: the three ways to take rlpg. Slow-ish (each configures a project), and
# meaningless under sanitizers, so they run in the plain build only.
if(NOT RLPG_SANITIZE)
  set(consumer_dir ${CMAKE_CURRENT_BINARY_DIR}/consumers)
  add_test(NAME consumer-install
    COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${consumer_dir}/prefix)
  foreach(mode find_package add_subdirectory fetch_content)
    add_test(NAME consumer-${mode}
      COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
        ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${consumer_dir}/${mode}
        --build-generator ${CMAKE_GENERATOR}
        --build-options -DRLPG_CONSUME=${mode} -DRLPG_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                        -DCMAKE_PREFIX_PATH=${consumer_dir}/prefix
                        -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
        --test-command rlpg-consumer)
    set_tests_properties(consumer-${mode} PROPERTIES LABELS consumer)
  endforeach()
  set_tests_properties(consumer-find_package PROPERTIES DEPENDS consumer-install)
  # Another minor version is another API: find_package must refuse it.
  add_test(NAME consumer-refuses-0.2
    COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -B ${consumer_dir}/refuses-0.2 -DRLPG_CONSUME=find_package -DRLPG_WANTS=0.2
      -DCMAKE_PREFIX_PATH=${consumer_dir}/prefix -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
  set_tests_properties(consumer-refuses-0.2 PROPERTIES LABELS consumer DEPENDS consumer-install
    PASS_REGULAR_EXPRESSION "requested version \"0\\.2\"")
endif()

# The minimal example tracer.
if(TARGET rlpg-minimal-tracer)
  add_executable(rlpg-minimal-tests test_minimal.cpp)
  target_link_libraries(rlpg-minimal-tests PRIVATE rlpg-minimal-tracer rlpg_project_options
    Catch2::Catch2WithMain)
  target_compile_definitions(rlpg-minimal-tests PRIVATE
    $<$<VERSION_GREATER_EQUAL:${Catch2_VERSION},3>:RLPG_CATCH2_V3>)
  catch_discover_tests(rlpg-minimal-tests PROPERTIES LABELS minimal)
  add_test(NAME integration-minimal-snippet
    COMMAND ${CMAKE_COMMAND} -DDOC=${PROJECT_SOURCE_DIR}/docs/integration.md
            -DSOURCE=${PROJECT_SOURCE_DIR}/examples/minimal/minimal.hpp
            -P ${CMAKE_CURRENT_SOURCE_DIR}/snippet_in_source.cmake)
  set_tests_properties(integration-minimal-snippet PROPERTIES LABELS minimal)
  add_test(NAME minimal-integration-lines
    COMMAND ${PROJECT_SOURCE_DIR}/scripts/integration-lines.py ${PROJECT_SOURCE_DIR})
  set_tests_properties(minimal-integration-lines PROPERTIES LABELS minimal)
  add_test(NAME minimal-runs COMMAND rlpg-minimal 0.2 32 24)
  set_tests_properties(minimal-runs PROPERTIES
    PASS_REGULAR_EXPRESSION "guided / cosine at equal time: relMSE [0-9]" LABELS minimal)
endif()

# The example renderer.
if(TARGET rlpg-pathtracer)
  add_executable(rlpg-pathtracer-tests test_pathtracer.cpp test_bsdf.cpp test_scene_files.cpp)
  target_link_libraries(rlpg-pathtracer-tests PRIVATE rlpg-pathtracer rlpg_project_options
    Catch2::Catch2WithMain)
  target_compile_definitions(rlpg-pathtracer-tests PRIVATE
    RLPG_SHARED_SCENES="${PROJECT_SOURCE_DIR}/../shared/scenes"
    $<$<VERSION_GREATER_EQUAL:${Catch2_VERSION},3>:RLPG_CATCH2_V3>)
  catch_discover_tests(rlpg-pathtracer-tests PROPERTIES LABELS pathtracer)

  add_test(NAME render-cli-rejects-bad-input
    COMMAND rlpg-render --scene furnace --strategy magic)
  set_tests_properties(render-cli-rejects-bad-input PROPERTIES WILL_FAIL ON LABELS pathtracer)
  add_test(NAME render-cli-explains-bad-input
    COMMAND rlpg-render --scene furnace --strategy magic)
  set_tests_properties(render-cli-explains-bad-input PROPERTIES
    PASS_REGULAR_EXPRESSION "rlpg-render: unknown strategy 'magic'" LABELS pathtracer)
  add_test(NAME render-cli-rejects-bad-number COMMAND rlpg-render --scene furnace --spp 3x)
  set_tests_properties(render-cli-rejects-bad-number PROPERTIES
    PASS_REGULAR_EXPRESSION "--spp needs a number, not '3x'" LABELS pathtracer)
  add_test(NAME render-cli-refuses-a-negative-guide-memory
    COMMAND rlpg-render --scene furnace --guide-memory -1)
  set_tests_properties(render-cli-refuses-a-negative-guide-memory PROPERTIES
    PASS_REGULAR_EXPRESSION "--guide-memory must be in \\[0, 1048576\\] MiB, got -1"
    LABELS pathtracer)
  add_test(NAME render-cli-explains-that-the-exact-lookup-cannot-refine
    COMMAND rlpg-render --scene furnace --lookup exact --spp 1)
  set_tests_properties(render-cli-explains-that-the-exact-lookup-cannot-refine PROPERTIES
    PASS_REGULAR_EXPRESSION "--lookup exact needs --guide-memory 0" LABELS pathtracer)
  add_test(NAME render-cli-refuses-a-film-too-large
    COMMAND rlpg-render --scene furnace --width 8192 --height 8192 --spp 1)
  set_tests_properties(render-cli-refuses-a-film-too-large PROPERTIES
    PASS_REGULAR_EXPRESSION "8192 x 8192 pixels is larger than 33554432 pixels" LABELS pathtracer)
  # Limits of the address space: what a shared machine's memory limit does. Not under the
  # sanitizers, which reserve terabytes of address space themselves.
  if(NOT RLPG_SANITIZE)
    add_test(NAME render-cli-reports-threads-that-cannot-start
      COMMAND sh -c "ulimit -v 600000 && exec $<TARGET_FILE:rlpg-render> --scene furnace --threads 300 --spp 1 --width 8 --height 8 --out ${CMAKE_CURRENT_BINARY_DIR}/threads")
    set_tests_properties(render-cli-reports-threads-that-cannot-start PROPERTIES
      PASS_REGULAR_EXPRESSION "rlpg-render: cannot start thread [0-9]+ of 300" LABELS pathtracer)
    add_test(NAME render-cli-reports-memory-that-cannot-be-allocated
      COMMAND sh -c "ulimit -v 400000 && exec $<TARGET_FILE:rlpg-render> --scene furnace --strategy nee --width 5000 --height 5000 --spp 1 --out ${CMAKE_CURRENT_BINARY_DIR}/memory")
    set_tests_properties(render-cli-reports-memory-that-cannot-be-allocated PROPERTIES
      PASS_REGULAR_EXPRESSION "rlpg-render: out of memory for the render of a 5000 x 5000 film" LABELS pathtracer)
  endif()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/unlit.obj "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
  add_test(NAME render-cli-warns-of-a-scene-without-light
    COMMAND rlpg-render --scene ${CMAKE_CURRENT_BINARY_DIR}/unlit.obj --strategy nee --spp 1
            --width 8 --height 8 --out ${CMAKE_CURRENT_BINARY_DIR}/unlit)
  set_tests_properties(render-cli-warns-of-a-scene-without-light PROPERTIES
    PASS_REGULAR_EXPRESSION "warning: .*unlit.obj has no emitter" LABELS pathtracer)
  add_test(NAME render-cli-strict-refuses-a-scene-with-warnings
    COMMAND rlpg-render --scene ${CMAKE_CURRENT_BINARY_DIR}/unlit.obj --strict --spp 1
            --width 8 --height 8 --out ${CMAKE_CURRENT_BINARY_DIR}/unlit-strict)
  set_tests_properties(render-cli-strict-refuses-a-scene-with-warnings PROPERTIES
    WILL_FAIL TRUE LABELS pathtracer)
  add_test(NAME render-cli-strict-names-the-warning
    COMMAND rlpg-render --scene ${CMAKE_CURRENT_BINARY_DIR}/unlit.obj --strict --spp 1
            --width 8 --height 8 --out ${CMAKE_CURRENT_BINARY_DIR}/unlit-strict)
  set_tests_properties(render-cli-strict-names-the-warning PROPERTIES
    PASS_REGULAR_EXPRESSION "unlit.obj has no emitter.*--strict: a warning is an error"
    LABELS pathtracer)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/no-mtl.obj
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nmtllib nowhere.mtl\nf 1 2 3\n")
  add_test(NAME render-cli-warns-of-a-missing-mtllib
    COMMAND rlpg-render --scene ${CMAKE_CURRENT_BINARY_DIR}/no-mtl.obj --strategy nee --spp 1
            --width 8 --height 8 --out ${CMAKE_CURRENT_BINARY_DIR}/no-mtl)
  set_tests_properties(render-cli-warns-of-a-missing-mtllib PROPERTIES
    PASS_REGULAR_EXPRESSION "warning: .*no-mtl.obj: Material file \\[ nowhere.mtl \\] not found in a path : [^\n]*tests"
    LABELS pathtracer)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/flat-lamp.obj
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nmtllib flat-lamp.mtl\nf 1 2 3\nusemtl lamp\nf 1 2 4\n")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/flat-lamp.mtl "newmtl lamp\nKe 1 1 1\n")
  add_test(NAME render-cli-warns-of-faces-and-emitters-without-area
    COMMAND rlpg-render --scene ${CMAKE_CURRENT_BINARY_DIR}/flat-lamp.obj --strategy nee --spp 1
            --width 8 --height 8 --out ${CMAKE_CURRENT_BINARY_DIR}/flat-lamp)
  set_tests_properties(render-cli-warns-of-faces-and-emitters-without-area PROPERTIES
    PASS_REGULAR_EXPRESSION "1 of 2 faces have no area.*has emitters of no area" LABELS pathtracer)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/point-lit.xml
    "<scene><emitter type=\"point\"><point name=\"position\" value=\"0, 0, 2\"/></emitter>"
    "<sensor type=\"perspective\"/><shape type=\"rectangle\"/></scene>")
  add_test(NAME render-cli-warns-that-bsdf-sampling-misses-delta-lights
    COMMAND rlpg-render --scene ${CMAKE_CURRENT_BINARY_DIR}/point-lit.xml --compare nee,guided
            --spp 1 --width 8 --height 8 --out ${CMAKE_CURRENT_BINARY_DIR}/point-lit)
  set_tests_properties(render-cli-warns-that-bsdf-sampling-misses-delta-lights PROPERTIES
    PASS_REGULAR_EXPRESSION "warning: [^\n]*point-lit.xml has point, spot or directional lights, which only light samples find: guided renders without them"
    FAIL_REGULAR_EXPRESSION "nee renders without them" LABELS pathtracer)
  add_test(NAME render-cli-rejects-non-xml-scene
    COMMAND rlpg-render --scene ${PROJECT_SOURCE_DIR}/README.md)
  set_tests_properties(render-cli-rejects-non-xml-scene PROPERTIES
    PASS_REGULAR_EXPRESSION "scene files are Mitsuba 3 XML \\(.xml\\) or OBJ" LABELS pathtracer)
  # The report script in its quick mode, so that it stays working (it renders for seconds).
  if(NOT RLPG_SANITIZE)
    add_test(NAME report-quick
      COMMAND ${PROJECT_SOURCE_DIR}/scripts/report.sh --quick --render $<TARGET_FILE:rlpg-render>
              --out ${CMAKE_CURRENT_BINARY_DIR}/report-quick)
    set_tests_properties(report-quick PROPERTIES
      PASS_REGULAR_EXPRESSION "report: wrote .*results.md" LABELS report RUN_SERIAL ON)
  endif()
  # rlpg-render refuses the options after NAME with a message matching MESSAGE and exit
  # status 1, before it renders anything (cli_refuses.cmake).
  function(rlpg_cli_refuses name message)
    string(REPLACE ";" "|" args "--scene;furnace;${ARGN}")
    add_test(NAME render-cli-rejects-${name}
      COMMAND ${CMAKE_COMMAND} -DRENDER=$<TARGET_FILE:rlpg-render> "-DARGS=${args}"
              "-DMESSAGE=${message}" -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_refuses.cmake)
    set_tests_properties(render-cli-rejects-${name} PROPERTIES LABELS pathtracer)
  endfunction()
  rlpg_cli_refuses(bad-placement "--placement must be surfaces, box or hits"
    --placement everywhere)
  rlpg_cli_refuses(bad-patches "patches must be 32, 128 or 512"
    --strategy nee-guided --patches 100 --spp 1)
  rlpg_cli_refuses(bad-roulette "--roulette must be guided or classic" --roulette sometimes)
  rlpg_cli_refuses(bad-lookup "--lookup must be exact or cell" --lookup nearest)
  rlpg_cli_refuses(bad-cell-size "--cell-size must be above 0, got 0" --cell-size 0)
  rlpg_cli_refuses(bad-learn "--learn must be all, unsampled or mis-weighted" --learn everything)
  rlpg_cli_refuses(bad-combine "--combine must be equal or inverse-variance" --combine best)
  rlpg_cli_refuses(zero-spp "--spp must be at least 1, got 0" --spp 0)
  rlpg_cli_refuses(bad-learning-rate "--learning-rate must be in \\[0, 1\\], got 2"
    --learning-rate 2)
  rlpg_cli_refuses(bad-share "--share must be in \\(0, 1\\], got 0" --share 0)
  rlpg_cli_refuses(unwritable-guide "--save-guide .*: cannot write it"
    --strategy nee-guided --spp 1 --width 8 --height 8
    --save-guide ${CMAKE_CURRENT_BINARY_DIR}/no-such-dir/door.guide)
  rlpg_cli_refuses(missing-guide "--load-guide .*: rlpg::Guide::load: |cannot open it"
    --strategy nee-guided --load-guide ${CMAKE_CURRENT_BINARY_DIR}/no-such.guide --spp 1)
  rlpg_cli_refuses(unused-guide "--load-guide .*: nee does not guide.*--strict"
    --strict --strategy nee --load-guide ${CMAKE_CURRENT_BINARY_DIR}/no-such.guide --spp 1)
  rlpg_cli_refuses(bad-roulette-depth "--roulette-depth must be at least 1" --roulette-depth 0)
  rlpg_cli_refuses(negative-training "--train-spp must be at least 0, got -2" --train-spp -2)
  rlpg_cli_refuses(negative-training-time "--train-time must be at least 0, got -1"
    --train-time -1)
  rlpg_cli_refuses(zero-depth "--max-depth must be -1 \\(no limit\\) or at least 1, got 0"
    --max-depth 0)
  rlpg_cli_refuses(bad-branches "max_branches must be in \\[1, 64\\]"
    --strategy nee-guided --max-branches 65 --spp 1)
  rlpg_cli_refuses(bad-window "width must be finite and above 1"
    --strategy nee-guided --window-width 1 --spp 1)
  rlpg_cli_refuses(bad-split "max_split must be at least 1"
    --strategy nee-guided --max-split 0 --spp 1)
  rlpg_cli_refuses(unknown-strategy-in-a-comparison "unknown strategy 'foo'"
    --compare nee,foo --spp 1)
  rlpg_cli_refuses(spp-out-of-range
    "--spp must be an integer from -2147483648 to 2147483647, not 2147483648" --spp 2147483648)
  rlpg_cli_refuses(negative-seed "--seed must be an integer from 0 to [0-9]+, not -1" --seed -1)
  rlpg_cli_refuses(out-as-a-folder "--out .*/ names a folder: give a prefix in it"
    --spp 1 --out ${CMAKE_CURRENT_BINARY_DIR}/cli/)
  rlpg_cli_refuses(missing-scene-file "nowhere.xml: no such scene file"
    --scene ${CMAKE_CURRENT_BINARY_DIR}/nowhere.xml)
  rlpg_cli_refuses(unknown-scene "unknown scene 'nowhere' \\(built-in: cornell, door"
    --scene nowhere)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/huge.pfm "PF\n100000 100000\n-1\n0123456789")
  rlpg_cli_refuses(truncated-reference
    "huge.pfm: truncated PFM file: its header says 100000x100000 pixels"
    --spp 1 --width 8 --height 8 --reference ${CMAKE_CURRENT_BINARY_DIR}/huge.pfm)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/speck.xml
    "<scene><sensor type=\"perspective\"/><emitter type=\"constant\"/><shape type=\"sphere\">"
    "<float name=\"radius\" value=\"1e-28\"/></shape></scene>")
  rlpg_cli_refuses(scene-without-area "speck.xml:1: the scene's 3968 triangles all have no area"
    --scene ${CMAKE_CURRENT_BINARY_DIR}/speck.xml)
  # One file of each class the loader refuses: a Mitsuba 0.6 name in a 3.0 file, a lookat
  # that looks nowhere, an id given twice.
  foreach(case
      "camel|<shape type=\"rectangle\"><boolean name=\"faceNormals\" value=\"true\"/></shape>|'faceNormals' is a Mitsuba 0.6 name"
      "lookat|<shape type=\"rectangle\"><transform name=\"to_world\"><lookat origin=\"1,1,1\" target=\"1,1,1\"/></transform></shape>|<lookat> looks nowhere"
      "twice|<bsdf type=\"diffuse\" id=\"a\"/><bsdf type=\"diffuse\" id=\"a\"/><shape type=\"cube\"/>|a second object with id 'a'")
    string(REPLACE "|" ";" parts "${case}")
    list(GET parts 0 name)
    list(GET parts 1 body)
    list(GET parts 2 message)
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/refused-${name}.xml
      "<scene version=\"3.0.0\"><sensor type=\"perspective\"/>${body}</scene>")
    rlpg_cli_refuses(scene-file-${name} "refused-${name}.xml:1: .*${message}"
      --scene ${CMAKE_CURRENT_BINARY_DIR}/refused-${name}.xml)
  endforeach()
  add_test(NAME render-cli-says-one-spp-measures-no-variance
    COMMAND rlpg-render --scene furnace --strategy nee --spp 1 --width 8 --height 8
            --out ${CMAKE_CURRENT_BINARY_DIR}/cli/one-spp)
  set_tests_properties(render-cli-says-one-spp-measures-no-variance PROPERTIES
    PASS_REGULAR_EXPRESSION "variance by bounces before light: none measured"
    FAIL_REGULAR_EXPRESSION "nan" LABELS pathtracer)
  # A shared scene from the command line, when ../shared is there (the Catch2 tests say when
  # it is not).
  set(shared_ajar ${PROJECT_SOURCE_DIR}/../shared/scenes/veach-ajar/scene.xml)
  if(EXISTS ${shared_ajar})
    add_test(NAME render-cli-shared-scene
      COMMAND rlpg-render --scene ${shared_ajar} --strategy nee-guided --spp 2 --width 32
              --height 18 --out ${CMAKE_CURRENT_BINARY_DIR}/cli/veach-ajar)
    set_tests_properties(render-cli-shared-scene PROPERTIES
      PASS_REGULAR_EXPRESSION "nee-guided: 2 spp in" LABELS pathtracer)
  endif()
  add_test(NAME render-cli-compare
    COMMAND rlpg-render --scene furnace --compare nee,nee-guided --spp 4 --width 16 --height 16
            --out ${CMAKE_CURRENT_BINARY_DIR}/cli/furnace)
  set_tests_properties(render-cli-compare PROPERTIES
    PASS_REGULAR_EXPRESSION "nee-guided +[0-9.]+ +4 " LABELS pathtracer)
endif()
