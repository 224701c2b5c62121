#include "spinvar/methods/method.hpp"

#include <algorithm>
#include <stdexcept>

#include "io/json_reader.hpp"
#include "spinvar/common/contract.hpp"

namespace spinvar {

// The table: each entry is defined in framework/src/method_<name>.cpp.
extern const Method first_order_method;
extern const Method analytic_method;
extern const Method monte_carlo_method;
extern const Method quasi_monte_carlo_method;
extern const Method latin_hypercube_method;
extern const Method collocation_method;
extern const Method second_order_method;

void SamplingOptions::validate() const {
  detail::check_option(samples >= 2 && samples <= static_cast<std::size_t>(max_samples),
                       "SamplingOptions", "samples", static_cast<double>(samples),
                       "must be from 2 to " + std::to_string(max_samples));
}

const std::vector<const Method*>& methods() {
  static const std::vector<const Method*> table = {
      &first_order_method,     &analytic_method,    &monte_carlo_method, &quasi_monte_carlo_method,
      &latin_hypercube_method, &collocation_method, &second_order_method};
  return table;
}

const Method* find_method(std::string_view name) {
  for (const Method* m : methods())
    if (m->name == name) return m;
  return nullptr;
}

std::vector<std::string> method_names() {
  std::vector<std::string> names;
  for (const Method* m : methods()) names.emplace_back(m->name);
  return names;
}

std::string unknown_method_message(std::string_view name) {
  const std::vector<std::string> known = method_names();
  return "unknown method " + detail::in_quotes(name) +
         " (expected one of: " + detail::join_list(known) + ")" + detail::suggestion(name, known);
}

std::string method_label(std::string_view name) {
  const Method* m = find_method(name);
  return std::string(m ? m->label : name);
}

MethodSpec method_spec(std::string_view name, std::any options) {
  const Method* m = find_method(name);
  if (!m) throw std::invalid_argument(unknown_method_message(name));
  MethodSpec s{m, std::move(options)};
  if (!s.options.has_value() && m->read_options)
    s.options =
        m->read_options(detail::Reader("method_spec"), boost::json::object(), std::string(name));
  return s;
}

}  // namespace spinvar
