// The counting global operator new/delete of the test_environment binary: defined once, in
// test_no_allocation.cpp (a second replacement of operator new would clash); other tests of the
// binary read the counter here.
#pragma once

namespace helicontrol {
namespace test {

/// Number of calls to the global operator new / new[] since the start of the program.
long allocation_count() noexcept;

}  // namespace test
}  // namespace helicontrol
