# `semfield batch` through Snakemake (pytest, with Debian's python and snakemake): the local
# batch and the table checks, and the batch on a single-node Slurm cluster that the test starts
# (tests/batch/slurm_cluster.sh), skipped, with the reason, where the machine cannot start one.
set(python /usr/bin/python3)
if(DEFINED Python3_EXECUTABLE)
  set(python "${Python3_EXECUTABLE}")
endif()
foreach(part local slurm)
  if(part STREQUAL local)
    set(select "not slurm")
  else()
    set(select "slurm")
  endif()
  add_test(NAME batch.${part}
           COMMAND "${python}" -m pytest -q -rs -p no:cacheprovider -k "${select}"
                   "${CMAKE_CURRENT_SOURCE_DIR}/test_batch.py")
  set_tests_properties(batch.${part} PROPERTIES
    ENVIRONMENT "SEMFIELD_CLI=$<TARGET_FILE:semfield_cli>;OMP_NUM_THREADS=2"
    TIMEOUT 1200)
endforeach()
set_tests_properties(batch.slurm PROPERTIES SKIP_REGULAR_EXPRESSION "[0-9]+ skipped")
