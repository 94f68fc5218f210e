# The training runs of the profile-guided build (cmake/pgo.cmake): the
# real-time paths a release binary is timed on. The massless engine's
# maneuvers on each vehicle (EPS, manual and hydraulic steering) and the
# steering bench's timing loop. Run with -DSTEERLAB=... -DPROFILE=... -DOUT=...
file(REMOVE_RECURSE ${PROFILE})
file(MAKE_DIRECTORY ${OUT})
set(runs
	"run,weave,--duration,10,--quiet"
	"run,step,--duration,5,--quiet"
	"run,sine-dwell,--duration,5,--quiet"
	"run,slalom,--duration,5,--quiet"
	"run,weave,--input,torque,--amplitude,2,--duration,5,--quiet"
	"run,weave,--vehicle,ev,--duration,5,--quiet"
	"run,weave,--vehicle,minivan,--duration,5,--quiet"
	"bench,perf,-o,${OUT}")
foreach(r IN LISTS runs)
	string(REPLACE "," ";" args "${r}")
	execute_process(COMMAND ${STEERLAB} ${args} RESULT_VARIABLE rc OUTPUT_QUIET
		ERROR_VARIABLE err
		WORKING_DIRECTORY ${OUT})
	if(NOT rc EQUAL 0)
		string(REPLACE ";" " " shown "${args}")
		message(FATAL_ERROR "profile training: steerlab ${shown} failed (${rc}): ${err}")
	endif()
endforeach()
