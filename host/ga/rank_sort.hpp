// The sort of the GA's rank keys (a cost's bits made to ascend with it, the slot in the low word): every
// generation sorts a population's children by them, so it is on the generation loop's path.
#pragma once
#include <cstdint>

namespace pe::ga {

// Sorts [first, last) ascending, as std::sort does.
void radix_sort(std::uint64_t* first, std::uint64_t* last);

}  // namespace pe::ga
