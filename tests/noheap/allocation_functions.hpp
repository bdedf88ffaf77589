// Every replaceable global allocation function (operator new and delete in
// all their forms), defined once in allocation_functions.cpp for the test
// programs that watch the heap. Each allocation is reported to
// noteAllocation(), which the program linking them defines (count all after a
// point, count one thread's), then served by malloc / aligned_alloc; every
// pointer goes back through free(), so nothing escapes the count.
#pragma once

#include <cstddef>

void noteAllocation(std::size_t size) noexcept;
