# The README's usage example must be examples/quickstart/main.cpp, verbatim.
file(READ "${README}" readme)
file(READ "${EXAMPLE}" example)
string(FIND "${readme}" "```cpp\n${example}```" pos)
if(pos EQUAL -1)
  message(FATAL_ERROR "README.md's usage block differs from ${EXAMPLE}; paste the file again")
endif()
