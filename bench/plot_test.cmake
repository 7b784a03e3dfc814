# ctest bench.plot_ratios: bench/plot.py draws the ratios.json that phongcl_ratios wrote
# (the rows' keys as the program writes them), and the file is a PNG of a real size.
#   cmake -DPYTHON=python3 -DPLOT=bench/plot.py -DRATIOS=ratios.json -DOUT=plot.png -P plot_test.cmake
file(REMOVE ${OUT})
execute_process(COMMAND ${PYTHON} ${PLOT} --ratios ${RATIOS} --out ${OUT} RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "bench/plot.py failed (${status}) on ${RATIOS}")
endif()
file(READ ${OUT} head LIMIT 24 HEX)
string(SUBSTRING "${head}" 0 16 signature)
if(NOT signature STREQUAL "89504e470d0a1a0a")
  message(FATAL_ERROR "${OUT} is not a PNG (it starts ${signature})")
endif()
# The IHDR chunk: width and height, big-endian, at bytes 16 and 20.
string(SUBSTRING "${head}" 32 8 width_hex)
string(SUBSTRING "${head}" 40 8 height_hex)
math(EXPR width "0x${width_hex}")
math(EXPR height "0x${height_hex}")
if(width LESS 400 OR height LESS 300)
  message(FATAL_ERROR "${OUT} is ${width} x ${height} pixels: not the plot")
endif()
message(STATUS "${OUT}: ${width} x ${height} PNG")
