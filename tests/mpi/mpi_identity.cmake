# ctest driver (only when MPI is found): the same robustness study in one process, under mpirun with one rank and
# with two ranks; robustness.csv and robustness.json must be equal byte for byte, and every flight in the journal once.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(study robustness ${SOURCE_DIR}/config/paper_helix.yaml --samples 6 --seed 11
    --scale vehicle.mass_kg=0.85:1.15 --scale vehicle.inertia_diag_kgm2=0.8:1.2 --scale wind.gust.velocity_ned_mps=0:2
    --set duration_s=6 --set wind.gust.onset_s=2
    --controllers ${SOURCE_DIR}/config/controllers/mpc_backstepping_tuned.yaml
                  ${SOURCE_DIR}/config/controllers/cascaded_pid.yaml --quiet)
# Open MPI refuses root without --allow-run-as-root (CI runs as root) and more ranks than cores without
# --oversubscribe.
set(mpirun ${MPIEXEC} --oversubscribe --allow-run-as-root)
foreach(run single mpi1 mpi2)
  if(run STREQUAL "single")
    set(command ${CLI} ${study} --jobs 1 --out ${WORK_DIR}/${run})
  elseif(run STREQUAL "mpi1")
    set(command ${mpirun} -np 1 ${CLI} ${study} --mpi --out ${WORK_DIR}/${run})
  else()
    set(command ${mpirun} -np 2 ${CLI} ${study} --mpi --out ${WORK_DIR}/${run})
  endif()
  execute_process(COMMAND ${command} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${run}: exit ${rc}\n${out}\n${err}")
  endif()
endforeach()
foreach(run mpi1 mpi2)
  foreach(file robustness.csv robustness.json)
    execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${WORK_DIR}/single/${file} ${WORK_DIR}/${run}/${file}
                    RESULT_VARIABLE differ)
    if(differ)
      message(FATAL_ERROR "${run}/${file} differs from the single-process study's")
    endif()
  endforeach()
  file(STRINGS ${WORK_DIR}/${run}/flights.jsonl lines)
  list(LENGTH lines count)
  if(NOT count EQUAL 12)
    message(FATAL_ERROR "${run}/flights.jsonl: ${count} records, expected 12 (each flight once)")
  endif()
endforeach()
message(STATUS "robustness: single process, 1 rank and 2 ranks: the same files")

# The tuner over ranks: every evaluation's flights distributed as a batch (a context per candidate); history.csv and
# tuned.yaml equal the single process's byte for byte.
set(tune tune --controller ${SOURCE_DIR}/config/controllers/mpc_backstepping_paper.yaml
    --scenarios ${SOURCE_DIR}/config/paper_helix.yaml --search outer.horizontal.input_weight=1:200:log
    --search outer.horizontal.cost_horizon=6:14 --scale vehicle.mass_kg=0.85:1.15 --samples 3 --budget 8
    --set duration_s=6 --set wind.gust.onset_s=2 --quiet)
execute_process(COMMAND ${CLI} ${tune} --jobs 1 --out ${WORK_DIR}/tune_single RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "tune single: exit ${rc}\n${err}")
endif()
execute_process(COMMAND ${mpirun} -np 2 ${CLI} ${tune} --mpi --out ${WORK_DIR}/tune_mpi2 RESULT_VARIABLE rc
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "tune mpi2: exit ${rc}\n${err}")
endif()
foreach(file history.csv tuned.yaml)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${WORK_DIR}/tune_single/${file} ${WORK_DIR}/tune_mpi2/${file}
                  RESULT_VARIABLE differ)
  if(differ)
    message(FATAL_ERROR "tune: ${file} over 2 ranks differs from the single process's")
  endif()
endforeach()
message(STATUS "tune: single process and 2 ranks: the same files")
