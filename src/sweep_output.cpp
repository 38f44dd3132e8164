// Sweep outputs (issue 5; docs/sweeps.md "Outputs"). results.jsonl is the record: the other
// files are derived from it by finalize_outputs, both after a run and after merge_shards, so a
// merge reproduces a single run byte for byte.
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>

#include <unistd.h>

#include "interrupt.hpp"
#include "io.hpp"
#include "json_reader.hpp"
#include "sweep_detail.hpp"
#include "units.hpp"

namespace boostdesign::sweep_detail {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

StagedFile::StagedFile(std::string path) : path_(std::move(path)) {
  remove_stale_temporaries(path_);
  temp_ = temp_path_for(path_);
  file_ = std::fopen(temp_.c_str(), "wb");
  if (file_ == nullptr) throw OutputError("cannot write " + path_ + ": " + std::strerror(errno));
}

StagedFile::~StagedFile() {
  if (file_ != nullptr) std::fclose(file_);
  if (!committed_) std::remove(temp_.c_str());
}

void StagedFile::write(std::string_view text) {
  if (file_ == nullptr || std::fwrite(text.data(), 1, text.size(), file_) != text.size())
    throw OutputError("cannot write " + path_ + ": " + std::strerror(errno));
}

void StagedFile::close() {
  if (file_ == nullptr) return;
  const bool ok = std::fflush(file_) == 0 && ::fsync(::fileno(file_)) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed) throw OutputError("cannot write " + path_ + ": " + std::strerror(errno));
}

void StagedFile::hand_over(AtomicFileSet& set) {
  close();
  set.adopt(temp_, path_);
  committed_ = true;  // the set owns the temporary now
}

void StagedFile::commit() {
  close();
  if (std::rename(temp_.c_str(), path_.c_str()) != 0)
    throw OutputError("cannot write " + path_ + ": " + std::strerror(errno));
  committed_ = true;
}

std::string output_path(const std::string& out_dir, const char* name) {
  if (out_dir.empty()) return name;
  return out_dir.back() == '/' ? out_dir + name : out_dir + "/" + name;
}

namespace {

std::string dump_line(const ojson& j) { return j.dump(-1, ' ', false, ojson::error_handler_t::replace); }

// RFC 4180: quote a cell holding a separator, a quote or a line break.
std::string csv_cell(const ojson& v) {
  std::string s;
  if (v.is_null()) return s;
  s = v.is_string() ? v.get<std::string>() : dump_line(v);
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string csv_line(const std::vector<std::string>& cells) {
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i > 0) line += ',';
    line += csv_cell(ojson(cells[i]));
  }
  return line + "\n";
}

// XML 1.0 text and attribute escaping; control characters that XML forbids become '?'.
std::string xml_escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      case '\t': out += "&#9;"; break;
      case '\n': out += "&#10;"; break;
      case '\r': out += "&#13;"; break;
      default: out += c < 0x20 ? '?' : ch;
    }
  }
  return out;
}

// Metrics whose extreme is the worst case (docs/sweeps.md "summary.json").
enum class Sense { Lowest, Highest };
const std::vector<std::pair<std::string, Sense>>& worst_metrics() {
  static const std::vector<std::pair<std::string, Sense>> m{
      {"alpha_max", Sense::Lowest},         {"min_eig_P", Sense::Lowest},
      {"max_eig_lmi", Sense::Highest},      {"val_worst_ratio", Sense::Highest},
      {"val_vo_error", Sense::Highest},     {"val_fs_error", Sense::Highest},
      {"val_p1_hat_error", Sense::Highest}, {"val_p2_hat_error", Sense::Highest},
      {"val_settling_time", Sense::Highest}};
  return m;
}

struct Extreme {
  bool seen = false;
  double min = 0.0, max = 0.0;
  std::uint64_t min_point = 0, max_point = 0;
  void add(double v, std::uint64_t point) {
    if (!seen || v < min) min = v, min_point = point;
    if (!seen || v > max) max = v, max_point = point;
    seen = true;
  }
};

// Swept columns: identify a point (junit names, failing list) and are not result ranges.
struct ColumnRoles {
  std::vector<std::string> swept;   // grid keys, sample, Monte Carlo keys
  std::vector<std::string> ranged;  // every other column that may hold numbers
};

ColumnRoles column_roles(const std::vector<std::string>& columns) {
  ColumnRoles r;
  const auto status = std::find(columns.begin(), columns.end(), "status");
  for (auto it = columns.begin() + 1; it != status; ++it) r.swept.push_back(*it);
  for (auto it = status; it != columns.end(); ++it)
    if (*it != "status" && *it != "feasible" && *it != "validated" && *it != "pass" && *it != "reason")
      r.ranged.push_back(*it);
  return r;
}

struct Accumulator {
  SweepCounts counts;
  std::map<std::string, Extreme> extremes;  // ranged columns (and swept numeric ones)

  void add(const ojson& row, const ColumnRoles& roles) {
    ++counts.points;
    const std::string& status = row.at("status").get_ref<const std::string&>();
    if (row.at("pass").get<bool>()) {
      ++counts.passed;
    } else {
      ++counts.failed;
      if (status == "invalid_config") ++counts.invalid_config;
      else if (status == "infeasible") ++counts.infeasible;
      else if (status == "solver_failure") ++counts.solver_failure;
      else if (status == "design_refused") ++counts.design_refused;
      else if (status == "validation_failed") ++counts.validation_failed;
      else ++counts.error;
    }
    const auto point = row.at("point").get<std::uint64_t>();
    for (const auto* group : {&roles.swept, &roles.ranged})
      for (const std::string& c : *group) {
        const ojson& v = row.at(c);
        if (v.is_number() && c != "sample") extremes[c].add(v.get<double>(), point);
      }
  }
};

std::string point_label(const ojson& row, const ColumnRoles& roles) {
  std::string s = "point " + std::to_string(row.at("point").get<std::uint64_t>());
  for (std::size_t i = 0; i < roles.swept.size(); ++i) {
    s += i == 0 ? ": " : ", ";
    const ojson& v = row.at(roles.swept[i]);
    s += roles.swept[i] + "=" + (v.is_string() ? v.get<std::string>() : dump_line(v));
  }
  return s;
}

ojson summary_head(const OutputMeta& meta, const Accumulator& acc, const ColumnRoles& roles) {
  ojson s;
  s["sweep"] = meta.sweep;
  s["points"] = acc.counts.points;
  s["sweep_points"] = meta.sweep_points;
  if (meta.shard_count > 1) s["shard"] = {{"index", meta.shard_index}, {"count", meta.shard_count}};
  s["validated"] = meta.validated;
  s["counts"] = {{"pass", acc.counts.passed},
                 {"fail", acc.counts.failed},
                 {"invalid_config", acc.counts.invalid_config},
                 {"infeasible", acc.counts.infeasible},
                 {"solver_failure", acc.counts.solver_failure},
                 {"design_refused", acc.counts.design_refused},
                 {"validation_failed", acc.counts.validation_failed},
                 {"error", acc.counts.error}};
  ojson worst = ojson::object();
  for (const auto& [column, sense] : worst_metrics()) {
    const auto it = acc.extremes.find(column);
    if (it == acc.extremes.end()) continue;
    const Extreme& e = it->second;
    const bool low = sense == Sense::Lowest;
    worst[column] = {{"sense", low ? "lowest" : "highest"},
                     {"value", low ? e.min : e.max},
                     {"point", low ? e.min_point : e.max_point}};
  }
  s["worst"] = worst;
  ojson ranges = ojson::object();
  for (const auto* group : {&roles.swept, &roles.ranged})
    for (const std::string& c : *group) {
      const auto it = acc.extremes.find(c);
      if (it == acc.extremes.end()) continue;
      ranges[c] = {{"min", it->second.min}, {"max", it->second.max}};
    }
  s["ranges"] = ranges;
  return s;
}

ojson failing_entry(const ojson& row, const ColumnRoles& roles) {
  ojson e;
  e["point"] = row.at("point");
  ojson values = ojson::object();
  for (const std::string& c : roles.swept) values[c] = row.at(c);
  e["values"] = values;
  e["status"] = row.at("status");
  e["reason"] = row.at("reason");
  return e;
}

template <class F>
void for_each_row(const std::string& jsonl_path, F&& f) {
  std::ifstream in(jsonl_path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + jsonl_path + ": " + std::strerror(errno));
  std::string line;
  while (std::getline(in, line)) f(ojson::parse(line));
  if (in.bad()) throw std::runtime_error("cannot read " + jsonl_path);
}

}  // namespace

SweepOutcome finalize_outputs(const OutputMeta& meta, StagedFile& jsonl, const std::string& out_dir) {
  jsonl.close();
  const ColumnRoles roles = column_roles(meta.columns);
  StagedFile csv(output_path(out_dir, kResultsCsv));
  StagedFile junit(output_path(out_dir, kJunit));
  StagedFile summary(output_path(out_dir, kSummary));

  // Pass 1: the CSV and every count, extreme and worst case.
  Accumulator acc;
  csv.write(csv_line(meta.columns));
  for_each_row(jsonl.temp_path(), [&](const ojson& row) {
    std::string line;
    for (std::size_t i = 0; i < meta.columns.size(); ++i) {
      if (i > 0) line += ',';
      line += csv_cell(row.at(meta.columns[i]));
    }
    csv.write(line + "\n");
    acc.add(row, roles);
  });

  // Pass 2: JUnit (its header needs the counts) and the failing points of the summary.
  const std::uint64_t errors = acc.counts.error;
  const std::uint64_t failures = acc.counts.failed - errors;
  const std::string counts = " tests=\"" + std::to_string(acc.counts.points) + "\" failures=\"" +
                             std::to_string(failures) + "\" errors=\"" + std::to_string(errors) + "\"";
  const std::string suite = xml_escape(meta.sweep);
  junit.write("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
  junit.write("<testsuites name=\"" + suite + "\"" + counts + ">\n");
  junit.write("  <testsuite name=\"" + suite + "\"" + counts + " skipped=\"0\">\n");
  std::string head = summary_head(meta, acc, roles).dump(2, ' ', false, ojson::error_handler_t::replace);
  head.resize(head.size() - 2);  // reopen the object: drop "\n}"
  summary.write(head + ",\n  \"failing\": [");
  bool first_failing = true;
  for_each_row(jsonl.temp_path(), [&](const ojson& row) {
    const std::string name = xml_escape(point_label(row, roles));
    if (row.at("pass").get<bool>()) {
      junit.write("    <testcase classname=\"" + suite + "\" name=\"" + name + "\"/>\n");
      return;
    }
    const std::string status = row.at("status").get<std::string>();
    const std::string reason = xml_escape(row.at("reason").get<std::string>());
    const char* element = status == "error" ? "error" : "failure";
    junit.write("    <testcase classname=\"" + suite + "\" name=\"" + name + "\">\n      <" + element +
                " type=\"" + xml_escape(status) + "\" message=\"" + reason + "\">" + reason + "</" +
                element + ">\n    </testcase>\n");
    summary.write(std::string(first_failing ? "\n    " : ",\n    ") + dump_line(failing_entry(row, roles)));
    first_failing = false;
  });
  junit.write("  </testsuite>\n</testsuites>\n");
  summary.write(first_failing ? "]\n}\n" : "\n  ]\n}\n");

  std::unique_ptr<StagedFile> shard;
  if (meta.sharded) {
    shard = std::make_unique<StagedFile>(output_path(out_dir, kShard));
    ojson s;
    s["format"] = 1;
    s["sweep"] = meta.sweep;
    s["fingerprint"] = meta.fingerprint;
    s["sweep_points"] = meta.sweep_points;
    s["shard"] = {{"index", meta.shard_index}, {"count", meta.shard_count}};
    s["validated"] = meta.validated;
    s["columns"] = meta.columns;
    shard->write(s.dump(2, ' ', false, ojson::error_handler_t::replace) + "\n");
  }

  SweepOutcome outcome;
  outcome.counts = acc.counts;
  AtomicFileSet set;  // all or nothing over an earlier result set
  for (StagedFile* f : {&jsonl, &csv, &junit, &summary, shard.get()}) {
    if (f == nullptr) continue;
    f->hand_over(set);
    outcome.files.push_back(f->path());
  }
  set.commit();
  // An unsharded output directory must not keep a stale shard marker from an earlier run.
  if (!shard) std::remove(output_path(out_dir, kShard).c_str());
  return outcome;
}

}  // namespace boostdesign::sweep_detail

namespace boostdesign {

using sweep_detail::OutputMeta;
using sweep_detail::StagedFile;

namespace {

[[noreturn]] void merge_fail(const std::string& what) { throw std::runtime_error("merge: " + what); }

OutputMeta read_shard_meta(const std::string& dir) {
  const std::string path = sweep_detail::output_path(dir, sweep_detail::kShard);
  nlohmann::json j;
  try {
    j = input::parse_json(input::read_input_file(path, "shard manifest"), path);
  } catch (const std::exception& e) {
    merge_fail(dir + " is not a shard output directory (" + path + "): " + e.what());
  }
  OutputMeta m;
  try {
    // Counts as JSON unsigned integers only: get<unsigned>() would cast a float or a negative.
    const auto count_at = [&](const nlohmann::json& v, const char* name) {
      if (!v.is_number_unsigned()) merge_fail(path + ": " + name + " = " + json_excerpt(v) + ": must be an unsigned integer");
      return v.get<std::uint64_t>();
    };
    if (j.at("format") != 1) merge_fail(path + ": unknown format " + json_excerpt(j.at("format")));
    m.sweep = j.at("sweep").get<std::string>();
    m.fingerprint = j.at("fingerprint").get<std::string>();
    m.sweep_points = count_at(j.at("sweep_points"), "sweep_points");
    const std::uint64_t index = count_at(j.at("shard").at("index"), "shard.index");
    const std::uint64_t count = count_at(j.at("shard").at("count"), "shard.count");
    if (count < 1 || count > kMaxShards || index < 1 || index > count)
      merge_fail(path + ": shard = " + json_excerpt(j.at("shard")) + ": must have 1 \u2264 index \u2264 count \u2264 " +
                 std::to_string(kMaxShards));
    m.shard_index = static_cast<unsigned>(index);
    m.shard_count = static_cast<unsigned>(count);
    m.validated = j.at("validated").get<bool>();
    m.columns = j.at("columns").get<std::vector<std::string>>();
  } catch (const nlohmann::json::exception& e) {
    merge_fail(path + ": " + e.what());
  }
  // What the writers rely on: the fixed columns, each once.
  const auto has = [&](const char* c) { return std::find(m.columns.begin(), m.columns.end(), c) != m.columns.end(); };
  if (m.columns.empty() || m.columns.front() != "point" || !has("status") || !has("pass") || !has("reason"))
    merge_fail(path + ": columns must start with \"point\" and hold \"status\", \"pass\" and \"reason\"");
  for (std::size_t i = 0; i < m.columns.size(); ++i)
    if (std::find(m.columns.begin(), m.columns.begin() + static_cast<std::ptrdiff_t>(i), m.columns[i]) !=
        m.columns.begin() + static_cast<std::ptrdiff_t>(i))
      merge_fail(path + ": column \"" + m.columns[i] + "\" is listed twice");
  return m;
}

// The "point" of a results.jsonl line: one strict JSON object (json_reader.hpp) holding every
// column, with the types the writers read (point, status, reason, pass).
std::uint64_t row_point(const std::string& line, const std::string& source, const std::vector<std::string>& columns) {
  nlohmann::ordered_json row;
  try {
    row = input::parse_ordered_json(line, source);
  } catch (const ConfigError& e) {
    merge_fail(source + ": not a result row: " + e.what());
  }
  if (!row.is_object()) merge_fail(source + ": not a result row: " + json_excerpt(row));
  for (const std::string& c : columns)
    if (!row.contains(c)) merge_fail(source + ": a result row lacks the column \"" + c + "\"");
  if (row.size() != columns.size()) merge_fail(source + ": a result row has columns that shard.json does not list");
  if (!row["point"].is_number_unsigned() || !row["status"].is_string() || !row["reason"].is_string() ||
      !row["pass"].is_boolean())
    merge_fail(source + ": a result row needs an unsigned \"point\", strings \"status\" and \"reason\", "
               "and a boolean \"pass\"");
  return row["point"].get<std::uint64_t>();
}

}  // namespace

SweepOutcome merge_shards(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  if (shard_dirs.empty()) merge_fail("no shard directories given");
  std::vector<OutputMeta> metas;
  for (const std::string& d : shard_dirs) metas.push_back(read_shard_meta(d));
  const OutputMeta& first = metas.front();
  const unsigned n = first.shard_count;
  std::vector<int> dir_of_shard(n, -1);
  for (std::size_t i = 0; i < metas.size(); ++i) {
    const OutputMeta& m = metas[i];
    if (m.sweep != first.sweep || m.fingerprint != first.fingerprint || m.sweep_points != first.sweep_points ||
        m.columns != first.columns ||
        m.validated != first.validated || m.shard_count != n)
      merge_fail(shard_dirs[i] + " is from another sweep or run than " + shard_dirs[0] +
                 " (name, sweep fingerprint, points, columns, validation or shard count differ)");
    if (m.shard_index < 1 || m.shard_index > n) merge_fail(shard_dirs[i] + ": shard index out of range");
    int& slot = dir_of_shard[m.shard_index - 1];
    if (slot >= 0) merge_fail(shard_dirs[i] + " and " + shard_dirs[static_cast<std::size_t>(slot)] +
                              " are both shard " + std::to_string(m.shard_index) + "/" + std::to_string(n));
    slot = static_cast<int>(i);
  }
  for (unsigned k = 0; k < n; ++k)
    if (dir_of_shard[k] < 0) merge_fail("shard " + std::to_string(k + 1) + "/" + std::to_string(n) + " is missing");

  make_directories(out_dir);
  StagedFile jsonl(sweep_detail::output_path(out_dir, sweep_detail::kResultsJsonl));
  std::vector<std::ifstream> rows(n);
  std::vector<std::string> sources(n);
  for (unsigned k = 0; k < n; ++k) {
    sources[k] = sweep_detail::output_path(shard_dirs[static_cast<std::size_t>(dir_of_shard[k])],
                                           sweep_detail::kResultsJsonl);
    rows[k].open(sources[k], std::ios::binary);
    if (!rows[k]) merge_fail("cannot read " + sources[k]);
  }
  // Point p is row p / N of shard p % N + 1: an interleave, streamed line by line.
  std::string line;
  for (std::uint64_t p = 0; p < first.sweep_points; ++p) {
    if ((p & 0xFFF) == 0) throw_if_interrupted();  // the staged files' destructors clean up
    const unsigned k = static_cast<unsigned>(p % n);
    if (!input::read_line(rows[k], line, sources[k]))
      merge_fail(sources[k] + " ends before point " + std::to_string(p));
    if (row_point(line, sources[k], first.columns) != p)
      merge_fail(sources[k] + ": expected point " + std::to_string(p) + ", found another row");
    jsonl.write(line + "\n");
  }
  for (unsigned k = 0; k < n; ++k)
    if (input::read_line(rows[k], line, sources[k])) merge_fail(sources[k] + " has rows beyond the sweep's points");

  OutputMeta merged = first;
  merged.shard_index = 1;
  merged.shard_count = 1;
  return sweep_detail::finalize_outputs(merged, jsonl, out_dir);
}

}  // namespace boostdesign
