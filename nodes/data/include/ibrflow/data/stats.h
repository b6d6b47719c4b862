// Order statistics the node families, the viewer and the editor share.
#pragma once

#include <vector>

namespace ibrflow::data {

// The median: the middle value, or the mean of the two middle values of an
// even count; 0 for none.
double median(std::vector<double> v);
// The upper median (the value at index n/2 of the sorted values): one of the
// values itself, for reports of measured times; 0 for none.
double upper_median(std::vector<double> v);

}  // namespace ibrflow::data
