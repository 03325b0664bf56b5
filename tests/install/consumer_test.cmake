# ctest install.consumer: installs the build tree BUILD into a fresh prefix; configures, builds and
# runs the out-of-tree CXX-only project SRC against it for each set of components (infer alone,
# base and infer, everything); and imports the installed Python package from the prefix.
set(work ${BUILD}/install-test)
file(REMOVE_RECURSE ${work})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out WORKING_DIRECTORY ${work})
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()
file(MAKE_DIRECTORY ${work})
run(${CMAKE_COMMAND} --install ${BUILD} --prefix ${work}/prefix)
foreach(components "infer" "base,infer" "")  # commas: a list would split the -D argument
  string(REPLACE "," "-" name "consumer-${components}")
  run(${CMAKE_COMMAND} -S ${SRC} -B ${work}/${name} -DCMAKE_PREFIX_PATH=${work}/prefix
      -DCMAKE_BUILD_TYPE=Release "-DHARMODT_COMPONENTS=${components}")
  run(${CMAKE_COMMAND} --build ${work}/${name})
  run(${work}/${name}/consumer)
  if(NOT out MATCHES "consumer ok")
    message(FATAL_ERROR "the consumer (${components}) printed: ${out}")
  endif()
  message(STATUS "${components}: ${out}")
endforeach()
if(PYTHON)  # the package installed under the prefix, not the build tree's
  set(site ${work}/prefix/lib/python3/dist-packages)
  run(${CMAKE_COMMAND} -E env PYTHONPATH=${site} ${PYTHON} -c
      "import harmodt\nprint(harmodt.__file__)\nprint(harmodt.make('cheetah-vel/vel-03').reset(seed=0)[0].shape)")
  if(NOT out MATCHES "^${site}/harmodt/__init__.py")
    message(FATAL_ERROR "harmodt was imported from elsewhere: ${out}")
  endif()
  message(STATUS "python: ${out}")
endif()
