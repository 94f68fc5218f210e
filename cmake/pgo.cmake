# Profile-guided optimisation of the release build (GCC).
#
# STEERLAB_PGO=ON (the release preset) builds the project twice: first an
# instrumented steerlab in pgo/build (-fprofile-generate), which runs the
# training maneuvers of cmake/pgo_train.cmake and leaves its profile in
# pgo/profile; then every target of this build with -fprofile-use of that
# profile. The floating-point options are the same in both (no fast-math,
# no contraction), so the optimiser may lay out, inline and unroll by the
# profile but not change a result: the traces are the same bits as a build
# without it (docs/BENCHMARKS.md, ## vehicle). The profile's file names are
# the objects' paths relative to each build folder (-fprofile-prefix-path),
# so the two builds find each other's files. A profile older than a source
# only weakens the optimisation (-Wno-coverage-mismatch); the training runs
# again at every build, after the instrumented steerlab is brought up to date.
option(STEERLAB_PGO "Profile-guided optimisation (GCC, optimised builds)" OFF)
set(STEERLAB_PGO_GENERATE "" CACHE PATH
	"internal: instrument for profile generation, writing the profile here")

if(STEERLAB_PGO_GENERATE)
	add_compile_options(-fprofile-generate=${STEERLAB_PGO_GENERATE}
		-fprofile-prefix-path=${CMAKE_BINARY_DIR} -fprofile-update=single)
	add_link_options(-fprofile-generate=${STEERLAB_PGO_GENERATE})
	return()
endif()
if(NOT STEERLAB_PGO)
	return()
endif()
if(NOT CMAKE_C_COMPILER_ID STREQUAL "GNU" OR STEERLAB_SANITIZE
   OR NOT CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$")
	message(STATUS "profile-guided optimisation off: it wants GCC and an optimised build without sanitizers")
	return()
endif()

set(STEERLAB_PGO_ACTIVE ON)
include(ExternalProject)
set(STEERLAB_PGO_DIR ${CMAKE_BINARY_DIR}/pgo)
ExternalProject_Add(steerlab_pgo_train
	SOURCE_DIR ${CMAKE_SOURCE_DIR}
	BINARY_DIR ${STEERLAB_PGO_DIR}/build
	STAMP_DIR ${STEERLAB_PGO_DIR}/stamp
	TMP_DIR ${STEERLAB_PGO_DIR}/tmp
	CMAKE_GENERATOR ${CMAKE_GENERATOR}
	CMAKE_ARGS -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
		-DCMAKE_C_COMPILER=${CMAKE_C_COMPILER}
		-DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
		-DSTEERLAB_PGO=OFF
		-DSTEERLAB_PGO_GENERATE=${STEERLAB_PGO_DIR}/profile
	BUILD_COMMAND ${CMAKE_COMMAND} --build . --target steerlab
	INSTALL_COMMAND ${CMAKE_COMMAND} -DSTEERLAB=${STEERLAB_PGO_DIR}/build/cli/steerlab
		-DPROFILE=${STEERLAB_PGO_DIR}/profile -DOUT=${STEERLAB_PGO_DIR}/out
		-P ${CMAKE_SOURCE_DIR}/cmake/pgo_train.cmake
	BUILD_ALWAYS ON
	USES_TERMINAL_BUILD ON)

add_compile_options(-fprofile-use=${STEERLAB_PGO_DIR}/profile
	-fprofile-prefix-path=${CMAKE_BINARY_DIR} -fprofile-partial-training
	-Wno-missing-profile -Wno-coverage-mismatch)

# Every compiled target of the folder DIR and below waits for the training.
function(steerlab_pgo_after_training dir)
	get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
	foreach(t IN LISTS targets)
		get_target_property(type ${t} TYPE)
		if(type MATCHES "^(STATIC_LIBRARY|SHARED_LIBRARY|MODULE_LIBRARY|OBJECT_LIBRARY|EXECUTABLE)$")
			add_dependencies(${t} steerlab_pgo_train)
		endif()
	endforeach()
	get_property(subs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
	foreach(s IN LISTS subs)
		steerlab_pgo_after_training(${s})
	endforeach()
endfunction()
