#pragma once
// Variance contributions on paper: the long-form CSV and stacked-area plots of the shares.
#include <filesystem>
#include <string>
#include <vector>

#include "spinvar/io/units.hpp"
#include "spinvar/methods/results.hpp"

namespace spinvar {

// case,speed,mode,parameter,sensitivity,std_part,share
std::string contributions_csv(const std::vector<ContributionRow>& rows);

// A gnuplot script (terminal included) drawing into `out` one panel per case of the shares of
// `mode` stacked against speed (in `units`); `title` starts every panel's title.
std::string shares_script(const std::vector<ContributionRow>& rows,
                          const std::vector<std::string>& cases, int mode, const std::string& title,
                          const std::filesystem::path& out,
                          FrequencyUnit units = FrequencyUnit::rad_per_s);

}  // namespace spinvar
