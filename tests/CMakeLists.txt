# One Catch2 executable per test folder. Every test gets the folder's ctest label; tests tagged
# [slow] (long Monte Carlo checks) are registered a second time under the label `slow` instead,
# so that `ctest -LE slow` is the quick default run and `ctest -L slow` the long one.
# Each case is its own ctest entry, named after the case, so case names must survive a CMake
# list: no `;`, no `[` or `]` outside the tags (catch.every_case_once below checks this).
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(otsimu_test_main STATIC test_main.cpp)
target_link_libraries(otsimu_test_main PUBLIC Catch2::Catch2)
# The paths only on the sources that name them: on every command line they would make each
# checkout's build miss the compiler cache.
set(otsimu_test_path_definitions
  "OTSIMU_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\""
  "OTSIMU_SHARED_DATA_DIR=\"${PROJECT_SOURCE_DIR}/../shared/data\""
  "OTSIMU_BINARY_DIR=\"${PROJECT_BINARY_DIR}\"")

function(otsimu_test_folder name folder label)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(${name} ${srcs})
  foreach(src IN LISTS srcs)
    file(STRINGS ${src} path_lines REGEX "OTSIMU_(SOURCE|SHARED_DATA|BINARY)_DIR" LIMIT_COUNT 1)
    if(path_lines)
      set_source_files_properties(${src} PROPERTIES COMPILE_DEFINITIONS "${otsimu_test_path_definitions}")
    endif()
  endforeach()
  target_link_libraries(${name} PRIVATE otsimu_test_main ${ARGN})
  otsimu_target_defaults(${name})
  # --warn NoTests: an entry whose name matches no case fails (exit 2) instead of passing empty.
  catch_discover_tests(${name} TEST_SPEC "~[slow]" EXTRA_ARGS --warn NoTests
    PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  # The [slow] discovery only where a source has the tag: elsewhere it finds nothing and warns.
  # (tools/build.sh re-runs cmake, so a folder's first [slow] case is picked up on the next build.)
  set(has_slow FALSE)
  foreach(src IN LISTS srcs)
    file(STRINGS ${src} slow_lines REGEX "\\[slow\\]" LIMIT_COUNT 1)
    if(slow_lines)
      set(has_slow TRUE)
    endif()
  endforeach()
  if(has_slow)
    catch_discover_tests(${name} TEST_SPEC "[slow]" TEST_PREFIX "slow:" EXTRA_ARGS --warn NoTests
      PROPERTIES LABELS slow DISCOVERY_TIMEOUT 60)
  endif()
  set_property(GLOBAL APPEND PROPERTY otsimu_catch_executables $<TARGET_FILE:${name}>)
endfunction()

otsimu_test_folder(test_fusion fusion unit otsimu::fusion)
otsimu_test_folder(test_calibration fusion/calibration unit otsimu::fusion)
# The counting global operator new of tests/support/counting_allocator.hpp, for the tests that
# prove a step allocates nothing (an object library: its replacements must be linked, not looked up).
add_library(otsimu_test_counting_allocator OBJECT support/counting_allocator.cpp)
target_include_directories(otsimu_test_counting_allocator PRIVATE ${PROJECT_SOURCE_DIR})
otsimu_target_defaults(otsimu_test_counting_allocator)
otsimu_test_folder(test_filters fusion/filters unit otsimu::fusion otsimu_test_counting_allocator)
otsimu_test_folder(test_characterisation fusion/characterisation unit otsimu::fusion)
otsimu_test_folder(test_sensors sim/sensors unit otsimu::sensors)
otsimu_test_folder(test_sim sim sim otsimu::sim)
# test_bench links HDF5 too: the HDF5 reader's tests write their own small files with the C API.
otsimu_test_folder(test_bench bench unit otsimu::bench otsimu_cli hdf5::hdf5)
otsimu_test_folder(test_regression regression regression otsimu::bench)
if(TARGET otsimu::render)
  otsimu_test_folder(test_render sim/render render otsimu::render otsimu::bench)
endif()

# Every Catch case, [slow] ones included, is run by exactly one ctest entry and every entry runs
# exactly one case: a name CMake splits or merges would otherwise pass silently.
get_property(catch_executables GLOBAL PROPERTY otsimu_catch_executables)
add_test(NAME catch.every_case_once COMMAND ${CMAKE_COMMAND} -DCTEST=${CMAKE_CTEST_COMMAND}
  -DTEST_DIR=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_ctest_counts.cmake
  ${catch_executables})
set_tests_properties(catch.every_case_once PROPERTIES LABELS unit)

# The size limits of the house: no source file above 700 lines, no function above 120.
add_executable(source_sizes style/source_sizes.cpp)
otsimu_target_defaults(source_sizes)
add_test(NAME style.source_sizes COMMAND source_sizes ${PROJECT_SOURCE_DIR}/fusion ${PROJECT_SOURCE_DIR}/sim
  ${PROJECT_SOURCE_DIR}/bench ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/fuzz)
# ... and the check itself finds a long body (with braces in strings and comments around it) and
# a long file.
add_test(NAME style.source_sizes_finds_offenders COMMAND sh -c [=[
  d=$(mktemp -d) && trap 'rm -rf "$d"' EXIT &&
  { echo 'int f(int x) {'; i=0; while [ $i -lt 121 ]; do echo '  x += 1;  // }'; i=$((i+1)); done;
    echo '  return x; }'; echo 'const char* s = "{";'; echo 'struct S { int g() const { return 1; } };'; } > "$d/long.cpp" &&
  out=$("$1" "$d"); test $? -eq 1 && echo "$out" | grep -q 'long.cpp:1: function of 123 lines' &&
  ! echo "$out" | grep -q 'file of' &&
  "$1" --max-file 100 "$d" | grep -q 'file of 125 lines']=] sh $<TARGET_FILE:source_sizes>)
set_tests_properties(style.source_sizes style.source_sizes_finds_offenders PROPERTIES LABELS unit)

# The command line: exit codes and messages for bad input, nothing written to --out on error.
if(TARGET otsimu)
  set(expect ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect.sh)
  set(data ${CMAKE_CURRENT_SOURCE_DIR}/cli/data)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/cli_out)
  add_test(NAME cli.help COMMAND ${expect} 0 "^$" - -- $<TARGET_FILE:otsimu> bench --help)
  # OSMesa (and the LLVM it brings) is loaded by `render` only: linked, it cost every otsimu
  # process 30-40 ms before main().
  add_test(NAME cli.no_osmesa_at_start COMMAND sh -c "ldd \"$1\" > ldd.txt && ! grep -i -e osmesa -e llvm ldd.txt" sh
           $<TARGET_FILE:otsimu>)
  set_tests_properties(cli.no_osmesa_at_start PROPERTIES LABELS unit WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # cmake --install, a project outside the tree with find_package(otsimu), and the .deb.
  add_test(NAME package.consumer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/consumer.sh ${PROJECT_BINARY_DIR}
           ${CMAKE_CURRENT_BINARY_DIR}/package_consumer)
  set_tests_properties(package.consumer PROPERTIES LABELS package TIMEOUT 300)  # not unit: the sanitizer build would need it in the consumer too
  add_test(NAME cli.unknown_key COMMAND ${expect} 2 "unknown_key.yaml:3:3: occlusion.acumulate_s: .*did you mean 'accumulate_s'" ${out}
    -- $<TARGET_FILE:otsimu> bench ${data}/unknown_key.yaml --out ${out})
  add_test(NAME cli.bad_value COMMAND ${expect} 2 "bad_value.yaml:3:15: ots.latency_ms: " ${out}
    -- $<TARGET_FILE:otsimu> simulate ${data}/bad_value.yaml --out ${out})
  add_test(NAME cli.malformed COMMAND ${expect} 2 "malformed.yaml:[0-9]+:[0-9]+:" ${out}
    -- $<TARGET_FILE:otsimu> bench ${data}/malformed.yaml --out ${out})
  add_test(NAME cli.out_of_range COMMAND ${expect} 2 "out_of_range.yaml:3:18: motion.amplitude_deg: .*in \\[0, 90\\]" ${out}
    -- $<TARGET_FILE:otsimu> bench ${data}/out_of_range.yaml --out ${out})
  add_test(NAME cli.missing_scenario COMMAND ${expect} 2 "no_such.yaml" ${out}
    -- $<TARGET_FILE:otsimu> bench ${data}/no_such.yaml --out ${out})
  add_test(NAME cli.bad_option COMMAND ${expect} 2 "--runs" ${out}
    -- $<TARGET_FILE:otsimu> bench ${data}/unknown_key.yaml --runs x --out ${out})
  set(synthetic ${PROJECT_SOURCE_DIR}/scenarios/tune/synthetic.yaml)
  add_test(NAME cli.tune_zero_budget COMMAND ${expect} 2 "--budget 0: nothing would be evaluated" ${out}
    -- $<TARGET_FILE:otsimu> tune ${synthetic} --filter eskf --budget 0 --out ${out})
  add_test(NAME cli.tune_bad_param COMMAND ${expect} 2 "unknown tuning parameter 'gyro_nois_scale'; did you mean 'gyro_noise_scale'.*valid: " ${out}
    -- $<TARGET_FILE:otsimu> tune ${synthetic} --filter eskf --params gyro_nois_scale --out ${out})
  add_test(NAME cli.tune_filter_not_run COMMAND ${expect} 2 "filter 'paper' is not in the filters of synthetic" ${out}
    -- $<TARGET_FILE:otsimu> tune ${synthetic} --filter paper --out ${out})
  set_tests_properties(cli.help cli.unknown_key cli.bad_value cli.malformed cli.out_of_range cli.missing_scenario
    cli.bad_option cli.tune_zero_budget cli.tune_bad_param cli.tune_filter_not_run PROPERTIES LABELS unit)
  # Real recordings: replay, pivot, allan.
  add_test(NAME cli.replay_bad_window COMMAND ${expect} 2 "--occlude expects START:END" ${out}
    -- $<TARGET_FILE:otsimu> replay --imu ${data}/small_imu.csv --ots ${data}/mostly_bad_ots.csv --filter eskf
       --occlude 5 --out ${out})
  add_test(NAME cli.replay_bad_filter COMMAND ${expect} 2 "--filter expects filter names" ${out}
    -- $<TARGET_FILE:otsimu> replay --imu ${data}/small_imu.csv --ots ${data}/mostly_bad_ots.csv --filter eskf,kalman
       --occlude 1:2 --out ${out})
  add_test(NAME cli.replay_missing_file COMMAND ${expect} 2 "no_such_imu.csv: cannot open" ${out}
    -- $<TARGET_FILE:otsimu> replay --imu ${data}/no_such_imu.csv --ots ${data}/mostly_bad_ots.csv --filter eskf
       --occlude 1:2 --out ${out})
  add_test(NAME cli.replay_rejected COMMAND ${expect} 2 "mostly_bad_ots.csv: rejected: 6 of 10 .*" ${out}
    -- $<TARGET_FILE:otsimu> replay --imu ${data}/small_imu.csv --ots ${data}/mostly_bad_ots.csv --filter eskf
       --occlude 1:2 --out ${out})
  add_test(NAME cli.replay_rejected_lines COMMAND ${expect} 2 "non_finite: 3 .lines 2, 4, 6." ${out}
    -- $<TARGET_FILE:otsimu> replay --imu ${data}/small_imu.csv --ots ${data}/mostly_bad_ots.csv --filter eskf
       --occlude 1:2 --out ${out})
  add_test(NAME cli.replay_bad_calibration COMMAND ${expect} 2 "bad_calibration.yaml:2:1: q_MI2: unknown key" ${out}
    -- $<TARGET_FILE:otsimu> replay --imu ${data}/small_imu.csv --ots ${data}/mostly_bad_ots.csv --filter eskf
       --calibration ${data}/bad_calibration.yaml --occlude 1:2 --out ${out})
  add_test(NAME cli.replay_equals_bench COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/replay_equals_bench.sh
    $<TARGET_FILE:otsimu> ${data} ${CMAKE_CURRENT_BINARY_DIR}/cli_replay)
  add_test(NAME cli.pivot COMMAND ${expect} 0 "^$" -
    -- $<TARGET_FILE:otsimu> pivot ${PROJECT_SOURCE_DIR}/../shared/data/pivot-poses/pivot_poses.txt)
  add_test(NAME cli.allan_too_short COMMAND ${expect} 2 "only 20 samples" ${out}
    -- $<TARGET_FILE:otsimu> allan ${data}/small_imu.csv --rate 100 --out ${out})
  # --figures png|pdf|svg (tests/cli/figures.sh).
  add_test(NAME cli.figures COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/figures.sh $<TARGET_FILE:otsimu> ${data}
    ${CMAKE_CURRENT_BINARY_DIR}/cli_figures)
  set_tests_properties(cli.figures PROPERTIES LABELS unit)
  # Sanity at the door of a real rig: units that cannot be right are named (tests/cli/replay_sanity.sh).
  foreach(case accel_in_g0 accel_in_mg gyro_deg_as_rad gyro_rad_as_deg time_ms_as_s time_ns_as_s columns_without_format
          zero_random_walk good)
    add_test(NAME cli.replay_sanity_${case} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/replay_sanity.sh
      $<TARGET_FILE:otsimu> ${CMAKE_CURRENT_BINARY_DIR}/cli_sanity ${case})
    set_tests_properties(cli.replay_sanity_${case} PROPERTIES LABELS unit)
  endforeach()
  # A scenario whose file name is not UTF-8 (Latin-1 "caf\xe9.yaml") runs, and its summary.json
  # names it with U+FFFD: the results of a finished run are never lost over a name.
  add_test(NAME cli.non_utf8_scenario_name COMMAND sh -c [=[
    d=$(mktemp -d) && trap 'rm -rf "$d"' EXIT && f="$d/$(printf 'caf\351').yaml" && cp "$2" "$f" &&
    "$1" bench "$f" --runs 2 --quiet --no-plots --out "$d/out" > /dev/null &&
    grep -q "$(printf 'caf\357\277\275').yaml" "$d/out/summary.json"]=] sh $<TARGET_FILE:otsimu> ${data}/sweep_small.yaml)
  set_tests_properties(cli.non_utf8_scenario_name PROPERTIES LABELS unit)
  # Hostile input (tests/cli/hostile.sh): exit 2 naming file and cause, fast, nothing written.
  foreach(case alias_cycle_bench alias_cycle_simulate alias_cycle_calibration billion_laughs deep_nesting
          long_unknown_key map_150k_keys map_150k_keys_flow include_merge_60k_keys
          scenario_dev_zero include_dev_zero include_passwd scenario_100mb second_document scenario_symlink_loop
          imu_sparse_2gb imu_one_long_line ots_directory allan_sparse_2gb
          accumulate_zero window_beyond_end filters_empty check_no_matching_scenario check_invalid_baseline
          check_baseline_300k_keys
          check_nothing_compared replay_no_overlap replay_one_ots_frame replay_short_imu replay_imu_gap pivot_identical_poses
          accumulate_huge rest_huge window_huge calibration_poses_huge imu_rate_huge name_slash name_dotdot name_not_utf8
          out_is_file out_under_file out_empty out_dev_null sigpipe sighup sighup_ignored stale_staging
          allan_constant csv_bom csv_wide_line)
    add_test(NAME cli.hostile_${case} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/hostile.sh
      $<TARGET_FILE:otsimu> ${CMAKE_CURRENT_BINARY_DIR}/cli_hostile ${case})
    set_tests_properties(cli.hostile_${case} PROPERTIES LABELS unit TIMEOUT 120)
  endforeach()
  # A real rig: BROAD (../shared/data/broad). A short cut end to end by default; the targets of the
  # README's section "A real rig: BROAD" on the three whole trials under the slow label.
  set(broad ${PROJECT_SOURCE_DIR}/../shared/data/broad)
  add_test(NAME cli.broad_short COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/broad_short.sh $<TARGET_FILE:otsimu> ${broad}
    ${CMAKE_CURRENT_BINARY_DIR}/cli_broad_short)
  set_tests_properties(cli.broad_short PROPERTIES LABELS unit)
  # motion.type: recorded on a 6 s cut of BROAD trial 03: simulate, bench and a missing file.
  add_test(NAME cli.recorded_motion COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/recorded_motion.sh $<TARGET_FILE:otsimu>
    ${broad} ${CMAKE_CURRENT_BINARY_DIR}/cli_recorded_motion)
  set_tests_properties(cli.recorded_motion PROPERTIES LABELS unit)
  # The simulator's real-rig errors: a clock offset found again by replay's calibration from motion.
  add_test(NAME cli.replay_rig_offset COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/replay_rig_offset.sh $<TARGET_FILE:otsimu>
    ${data} ${CMAKE_CURRENT_BINARY_DIR}/cli_replay_rig_offset)
  set_tests_properties(cli.replay_rig_offset PROPERTIES LABELS unit)
  # The claims of docs/tables_revisited.md (the paper's Tables 4 and 5 with a real rig's errors) on
  # the two study files at their own run counts (15 s of CPU: label slow).
  find_program(OTSIMU_PYTHON3 python3 REQUIRED)  # tools/setup.sh installs it
  if(OTSIMU_PYTHON3)
    add_test(NAME studies.tables_revisited COMMAND sh -c [=[
      d=$(mktemp -d) && trap 'rm -rf "$d"' EXIT &&
      "$1" bench "$2/table4_sources.yaml" "$2/table5_sources.yaml" --quiet --no-plots --out "$d/out" > /dev/null &&
      "$3" "$2/tables_fit.py" check "$d/out/runs.csv"]=] sh $<TARGET_FILE:otsimu> ${PROJECT_SOURCE_DIR}/scenarios/studies
      ${OTSIMU_PYTHON3})
    set_tests_properties(studies.tables_revisited PROPERTIES LABELS slow TIMEOUT 300)
  endif()
  # otsimu characterise on trial 09: the fragment, its sigmas, a twin that includes it, bad input.
  add_test(NAME cli.characterise_broad COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/characterise_broad.sh $<TARGET_FILE:otsimu>
    ${broad} ${data} ${CMAKE_CURRENT_BINARY_DIR}/cli_characterise_broad)
  set_tests_properties(cli.characterise_broad PROPERTIES LABELS unit)
  # otsimu twin end to end on a simulated recording, and its bad input.
  add_test(NAME cli.twin_self COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/twin_self.sh $<TARGET_FILE:otsimu>
    ${CMAKE_CURRENT_BINARY_DIR}/cli_twin_self)
  set_tests_properties(cli.twin_self PROPERTIES LABELS unit)
  # The twin of a real rig (issue 13): each BROAD trial's real gyro-only figure inside its fitted twin's band,
  # and missed by the twin with the paper's sensor models (about 6 CPU-minutes: label slow).
  add_test(NAME cli.twin_broad COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/twin_broad.sh $<TARGET_FILE:otsimu>
    ${PROJECT_SOURCE_DIR}/scenarios/real ${CMAKE_CURRENT_BINARY_DIR}/cli_twin_broad)
  set_tests_properties(cli.twin_broad PROPERTIES LABELS slow TIMEOUT 1200)
  add_test(NAME cli.broad_targets COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/broad_targets.sh $<TARGET_FILE:otsimu> ${broad}
    ${CMAKE_CURRENT_BINARY_DIR}/cli_broad_targets)
  set_tests_properties(cli.broad_targets PROPERTIES LABELS slow)
  set_tests_properties(cli.replay_bad_window cli.replay_bad_filter cli.replay_missing_file cli.replay_rejected
    cli.replay_rejected_lines cli.replay_bad_calibration cli.replay_equals_bench cli.pivot cli.allan_too_short
    PROPERTIES LABELS unit)
  # Sweeps, shards and merge (tests/cli/shard_merge.sh; GNU parallel from tools/setup.sh), and a
  # grid's values validated like any scenario key.
  add_test(NAME cli.shard_merge COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/shard_merge.sh $<TARGET_FILE:otsimu> ${data}
    ${CMAKE_CURRENT_BINARY_DIR}/cli_shard_merge)
  set_tests_properties(cli.shard_merge PROPERTIES LABELS sweep TIMEOUT 120)
  add_test(NAME cli.grid_bad_value COMMAND ${expect} 2 "--grid occlusion.accumulate_s=abc:1:1: occlusion.accumulate_s: " ${out}
    -- $<TARGET_FILE:otsimu> sweep ${data}/sweep_small.yaml --grid occlusion.accumulate_s=3,abc --out ${out})
  add_test(NAME cli.grid_unknown_key COMMAND ${expect} 2 "occlusion.acumulate_s: .*did you mean 'accumulate_s'" ${out}
    -- $<TARGET_FILE:otsimu> sweep ${data}/sweep_small.yaml --grid occlusion.acumulate_s=3 --out ${out})
  add_test(NAME cli.shard_bad COMMAND ${expect} 2 "--shard expects I/N" ${out}
    -- $<TARGET_FILE:otsimu> bench ${data}/sweep_small.yaml --shard 4/4 --out ${out})
  set_tests_properties(cli.grid_bad_value cli.grid_unknown_key cli.shard_bad PROPERTIES LABELS unit)
  # A real single-node Slurm (slurmctld, slurmd, munge on loopback, state under the build folder):
  # the job array of tools/slurm/sweep.sbatch with its dependent merge against one process.
  # Labels slurm and slow: not in the default run; .ci/run runs `-L slurm`.
  add_test(NAME cli.slurm_sweep COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/slurm_sweep.sh $<TARGET_FILE:otsimu> ${data}
    ${CMAKE_CURRENT_BINARY_DIR}/cli_slurm ${PROJECT_SOURCE_DIR}/../shared/slurm/slurm-local.sh)
  set_tests_properties(cli.slurm_sweep PROPERTIES LABELS "slurm;slow" TIMEOUT 180 RUN_SERIAL TRUE)

  # otsimu render (label render: needs OSMesa, and ffmpeg for the MP4).
  set(table4 ${PROJECT_SOURCE_DIR}/scenarios/paper/table4.yaml)
  add_test(NAME cli.render_clip COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/render_clip.sh $<TARGET_FILE:otsimu> ${table4}
    ${CMAKE_CURRENT_BINARY_DIR}/cli_render_clip)
  add_test(NAME cli.render_zero_size COMMAND ${expect} 2 "--size expects a width and a height above 0" -
    -- $<TARGET_FILE:otsimu> render ${table4} --size 0x480 --out ${out}.mp4)
  add_test(NAME cli.render_unwritable COMMAND ${expect} 2 "folder '/nonexistent/folder' does not exist" -
    -- $<TARGET_FILE:otsimu> render ${table4} --out /nonexistent/folder/clip.mp4)
  add_test(NAME cli.render_missing_ffmpeg COMMAND ${expect} 2 "ffmpeg '/no/such/ffmpeg' not found" ${out}_noffmpeg.mp4
    -- $<TARGET_FILE:otsimu> render ${table4} --from 5 --to 6 --format mp4 --ffmpeg /no/such/ffmpeg
    --out ${out}_noffmpeg.mp4)
  add_test(NAME cli.render_truncated COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/render_truncated.sh $<TARGET_FILE:otsimu>
    ${table4} ${CMAKE_CURRENT_BINARY_DIR}/cli_render_truncated)
  set(trocar_hand ${PROJECT_SOURCE_DIR}/scenarios/mis/trocar_hand_tactical.yaml)
  add_test(NAME cli.trocar_clip COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/trocar_clip.sh $<TARGET_FILE:otsimu>
    ${trocar_hand} ${CMAKE_CURRENT_BINARY_DIR}/cli_trocar_clip)
  add_test(NAME cli.trocar_clip_late COMMAND ${expect} 2 "--clip-from 20 must lie before the window's end" -
    -- $<TARGET_FILE:otsimu> trocar ${trocar_hand} --runs 1 --clip --clip-from 20 --out ${out}_trocar_late)
  add_test(NAME cli.trocar_clip_shaft COMMAND sh -c [=[
    printf 'include: %s\nscene: {shaft_length_mm: 250}\n' "$1" > "$2.yaml" &&
    "$3" 2 "draws models/mis.xml's 300 mm shaft; the scenario's scene.shaft_length_mm is 250" "$2" -- \
      "$4" trocar "$2.yaml" --runs 1 --clip --out "$2"]=] sh ${trocar_hand} ${out}_trocar_shaft ${expect}
    $<TARGET_FILE:otsimu>)
  set_tests_properties(cli.render_clip cli.render_zero_size cli.render_unwritable cli.render_missing_ffmpeg
    cli.render_truncated cli.trocar_clip cli.trocar_clip_late cli.trocar_clip_shaft PROPERTIES LABELS render)
endif()
