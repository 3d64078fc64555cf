# The downstream test (cmake -P): installs the build tree into WORK/prefix,
# writes a one-cell table with the installed `trajlut run`, then configures,
# builds and runs this folder's project against the installed package
# (find_package(trajlut) with CMAKE_PREFIX_PATH=WORK/prefix).
#   -DBUILD_DIR=... -DSOURCE_DIR=<repository> -DWORK=... -DGENERATOR=...
#   -DCXX_COMPILER=... -DBUILD_TYPE=...
foreach(var BUILD_DIR SOURCE_DIR WORK GENERATOR CXX_COMPILER BUILD_TYPE)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "downstream_test.cmake: -D${var}=... missing")
  endif()
endforeach()

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "failed (${rc}): ${cmd}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK})
set(prefix ${WORK}/prefix)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(file bin/trajlut include/trajlut/store/lookup_table.h include/trajlut/proto/messages.pb.h
             lib/cmake/trajlut/trajlutConfig.cmake lib/cmake/trajlut/trajlutConfigVersion.cmake)
  if(NOT EXISTS ${prefix}/${file})
    message(FATAL_ERROR "not installed: ${prefix}/${file}")
  endif()
endforeach()

set(table ${WORK}/catch.sqlite)
run(${prefix}/bin/trajlut run ${SOURCE_DIR}/examples/catch.yaml --db ${table} --grid-points 1
    --threads 2 --log-interval 0)

run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/downstream -B ${WORK}/build -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=${BUILD_TYPE} -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
    -DCMAKE_PREFIX_PATH=${prefix})
run(${CMAKE_COMMAND} --build ${WORK}/build)
run(${WORK}/build/trajlut_downstream ${table})
