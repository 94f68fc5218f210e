# Two executables from the same sources (main.c explains why): steerlab-gfx
# has every command; steerlab leaves out the drawing libraries and runs the
# commands that draw (render, demo, drive --view) in steerlab-gfx.
set(STEERLAB_CLI_SOURCES
	main.c
	cmd_bench.c
	cmd_run.c
	cmd_engines.c
	cmd_drive.c
	cmd_timing.c
	cmd_analysis.c
)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)

function(steerlab_cli target)
	target_compile_definitions(${target} PRIVATE
		STEERLAB_VERSION="${PROJECT_VERSION}"
		STEERLAB_ASSETS_DIR="${STEERLAB_ASSETS_DIR}")
	target_link_libraries(${target} PRIVATE steerlab_vehicle steerlab_haptics
		steerlab_analysis steerlab_steering steerlab_core PkgConfig::PLPLOT)
	# The CAN rigs, when the CAN backends are built (haptics/candrive.cmake).
	if(EXISTS ${CMAKE_SOURCE_DIR}/haptics/cia402.h)
		target_compile_definitions(${target} PRIVATE STEERLAB_HAVE_CANDRIVE=1)
	endif()
	# The vehicle model, when the vehicle is built (else drive runs the bench model).
	if(TARGET steerlab_vehicle)
		target_compile_definitions(${target} PRIVATE STEERLAB_HAVE_VEHICLE=1)
	endif()
endfunction()

add_executable(steerlab ${STEERLAB_CLI_SOURCES} plplot_lazy.c ode_lazy.c)
target_compile_definitions(steerlab PRIVATE STEERLAB_LIGHT=1)
steerlab_cli(steerlab)
# PLplot on first use (plplot_lazy.c): the library's soname for dlopen, and
# --as-needed so the linker drops libplplot (and what it pulls in) from the
# needed libraries once plplot_lazy.c defines every PLplot function used;
# -O1 for the linker's optimised hash tables (faster symbol lookup at start).
set(_plplot_so "")
foreach(_lib ${PLPLOT_LINK_LIBRARIES})
	if(_lib MATCHES "libplplot\\.so")
		get_filename_component(_real "${_lib}" REALPATH)
		get_filename_component(_name "${_real}" NAME)
		string(REGEX REPLACE "^(libplplot\\.so\\.[0-9]+).*$" "\\1" _plplot_so "${_name}")
	endif()
endforeach()
if(_plplot_so)
	target_compile_definitions(steerlab PRIVATE STEERLAB_PLPLOT_SONAME="${_plplot_so}")
endif()
# libode the same way (ode_lazy.c): only --engine ode and the comparisons call it.
pkg_check_modules(ODE REQUIRED ode)
set(_ode_so "")
foreach(_lib ${ODE_LINK_LIBRARIES})
	if(_lib MATCHES "libode\\.so")
		get_filename_component(_real "${_lib}" REALPATH)
		get_filename_component(_name "${_real}" NAME)
		string(REGEX REPLACE "^(libode\\.so\\.[0-9]+).*$" "\\1" _ode_so "${_name}")
	endif()
endforeach()
if(_ode_so)
	target_compile_definitions(steerlab PRIVATE STEERLAB_ODE_SONAME="${_ode_so}")
endif()
# and libsocketcan (socketcan_lazy.c), when the CAN backend is built.
if(EXISTS ${CMAKE_SOURCE_DIR}/haptics/candrive.cmake)
	pkg_check_modules(SOCKETCAN REQUIRED libsocketcan)
	target_sources(steerlab PRIVATE socketcan_lazy.c)
	foreach(_lib ${SOCKETCAN_LINK_LIBRARIES})
		if(_lib MATCHES "libsocketcan\\.so")
			get_filename_component(_real "${_lib}" REALPATH)
			get_filename_component(_name "${_real}" NAME)
			string(REGEX REPLACE "^(libsocketcan\\.so\\.[0-9]+).*$" "\\1" _can_so
			       "${_name}")
			target_compile_definitions(steerlab PRIVATE
				STEERLAB_SOCKETCAN_SONAME="${_can_so}")
		endif()
	endforeach()
	target_include_directories(steerlab PRIVATE ${SOCKETCAN_INCLUDE_DIRS})
endif()
target_include_directories(steerlab PRIVATE ${ODE_INCLUDE_DIRS})
target_compile_options(steerlab PRIVATE ${ODE_CFLAGS_OTHER})
target_link_libraries(steerlab PRIVATE ${CMAKE_DL_LIBS})
target_link_options(steerlab PRIVATE -Wl,--as-needed -Wl,-O1)

add_executable(steerlab-gfx ${STEERLAB_CLI_SOURCES} cmd_demo.c cmd_drive_view.c cmd_render.c)
steerlab_cli(steerlab-gfx)
target_link_libraries(steerlab-gfx PRIVATE steerlab_render)
# steerlab runs steerlab-gfx from its own folder: build them together.
add_dependencies(steerlab steerlab-gfx)

install(TARGETS steerlab steerlab-gfx)
