// reports/render.sh on the small fixture folder tests/fixtures/suite-small (synthetic numbers in the
// suite's file formats): the report renders, its sections and figures are there, the exports are right.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_runner.hpp"
#include "bench/lib/suite_summary.hpp"

namespace test_report {
namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// What every patch of render_patched_fixture starts with: d, the folder, and edit(path, change), which rewrites
// the CSV at path after change(rows) changed its rows in place (change may return new column names).
const char* const kPatchPrelude =
    "import csv, shutil, sys\n"
    "d = sys.argv[1]\n"
    "def edit(path, change):\n"
    "    rows = list(csv.DictReader(open(path, newline='')))\n"
    "    cols = change(rows) or list(rows[0].keys())\n"
    "    with open(path, 'w', newline='') as f:\n"
    "        w = csv.DictWriter(f, cols)\n"
    "        w.writeheader()\n"
    "        w.writerows(rows)\n";

// A fresh copy of the fixture folder in the temporary folder (its figures and report removed), patched by the
// Python script kPatchPrelude + `patch` (run with the folder as its argument) and rendered; the report's text.
// Fails the test (empty text) where the patch or the renderer fails.
std::string render_patched_fixture(const fs::path& dir, const std::string& patch) {
  fs::remove_all(dir);
  fs::copy(fs::path(THROWBENCH_SOURCE_DIR) / "tests/fixtures/suite-small", dir, fs::copy_options::recursive);
  fs::remove_all(dir / "figures");
  fs::remove(dir / "report.md");
  std::ofstream(dir / "patch.py") << kPatchPrelude << patch;
  if (std::system(("/usr/bin/python3 " + (dir / "patch.py").string() + " " + dir.string()).c_str()) != 0) {
    ADD_FAILURE() << "patch.py failed";
    return "";
  }
  const std::string cmd = std::string(THROWBENCH_SOURCE_DIR) + "/reports/render.sh " + dir.string() + " > " +
                          (dir / "render.log").string() + " 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    ADD_FAILURE() << read(dir / "render.log");
    return "";
  }
  return read(dir / "report.md");
}

// One test (ctest runs each test in its own process; rendering takes a while): render once, check all.
TEST(Report, RendersFromTheFixtureFolder) {
  const fs::path dir = fs::temp_directory_path() / ("tb_test_report_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::copy(fs::path(THROWBENCH_SOURCE_DIR) / "tests/fixtures/suite-small", dir, fs::copy_options::recursive);
  fs::remove_all(dir / "figures");
  fs::remove(dir / "report.md");
  const std::string cmd = std::string(THROWBENCH_SOURCE_DIR) + "/reports/render.sh " + dir.string() + " > " +
                          (dir / "render.log").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read(dir / "render.log");
  const std::string md = read(dir / "report.md");
  for (const char* heading :
       {"# Benchmark report: suite-small", "## The paper's results beside ours", "## Backends at a glance",
        "### Performance profile", "## Maximum reachable goal (max-range)", "## Results per scenario",
        "### paper-a2-torque70-nobalance", "## Time per run over repetitions", "## Where the time goes",
        "## Convergence", "## How far apart the backends' solutions are", "## Scaling with the problem size",
        "## Solved scenarios: the motions", "### Balance constraint on and off",
        "### Approach 1 and Approach 2: paper-a1 vs paper-a2 (paper Fig. 8)"})
    EXPECT_NE(md.find(heading), std::string::npos) << heading;
  // Means and tables in CPU time, labelled, with wall time beside; the time split names its clock.
  for (const char* text : {"| SGM CPU time [s] | SGM CPU / best | SGM wall time [s] | SGM wall / best |",
                           "| CPU median [s] | CPU min [s] | CPU max [s] | CPU CV | wall median [s] | wall CV |",
                           "| iterations | CPU [s] | wall [s] | objective |", "**Which clock:**",
                           "| backend | sizes | fitted log-log slope k (CPU time ~ n^k) |"})
    EXPECT_NE(md.find(text), std::string::npos) << text;
  // The split of the fixture's SQP: evaluations 45 %, linear algebra 30 %, the rest 25 % of its wall time.
  EXPECT_NE(md.find("| sqp | 5 | 3.626 | 3.589 | 45 % | 30 % | 25 % |"), std::string::npos) << md;
  // Scaling: three sizes give a fitted slope (the fixture's SQP: time ~ f^1.05 for 9N + 6 variables).
  EXPECT_NE(md.find("| sqp | 3 | 1.54 |"), std::string::npos);
  // One convergence figure per problem, variants included, every backend on it (SLSQP's delta = 0.05 run).
  for (const char* f : {"convergence_paper-a1.png", "convergence_paper-a2.png", "convergence_paper-a2_delta_0.05.png",
                        "convergence_paper-a2_delta_0.0125.png", "approaches_paper-a1_paper-a2.png"})
    EXPECT_NE(md.find(std::string("(figures/") + f + ")"), std::string::npos) << f;
  EXPECT_NE(md.find("Both measures are the **verified** ones"), std::string::npos);
  // An animation (GIF) of each solved motion, linked.
  const std::regex gif(R"(\[Animation of the motion \(GIF, (\d+) frames\)\]\((figures/[^)]+\.gif)\))");
  int gifs = 0;
  for (auto it = std::sregex_iterator(md.begin(), md.end(), gif); it != std::sregex_iterator(); ++it) {
    const fs::path p = dir / (*it)[2].str();
    ASSERT_TRUE(fs::exists(p)) << p;
    EXPECT_EQ(read(p).substr(0, 6), "GIF89a") << p;
    EXPECT_GT(std::stoi((*it)[1].str()), 10);
    ++gifs;
  }
  EXPECT_EQ(gifs, 4);  // paper-a1, paper-a2, paper-a2-torque70 and its -nobalance twin

  // Every figure the report links exists and is a PNG.
  const std::regex img(R"(!\[[^\]]*\]\((figures/[^)]+\.png)\))");
  int images = 0;
  for (auto it = std::sregex_iterator(md.begin(), md.end(), img); it != std::sregex_iterator(); ++it) {
    const fs::path p = dir / (*it)[1].str();
    ASSERT_TRUE(fs::exists(p)) << p;
    const std::string head = read(p).substr(0, 8);
    EXPECT_EQ(head, std::string("\x89PNG\r\n\x1a\n", 8)) << p;
    ++images;
  }
  // profiles, SGM, time split, 6 convergence (4 scenarios, 2 variants), scaling, 4 motions + 4 snapshot strips,
  // the A1-vs-A2 overlay, balance, max range
  EXPECT_EQ(images, 21);

  // The paper's row for Approach 2 and ours beside it: max goal 13.1 from the fixture's max-range file.
  EXPECT_NE(md.find("| Approach 2, bounds (28) | 13 | 13.1 | (4.6793, 0.3393) |"), std::string::npos);
  // Warm start in the fixture: cold 1.2 s vs warm 0.3 s per goal -> 4x.
  EXPECT_NE(md.find("4.00×"), std::string::npos);
  // slsqp says success on 4 runs that are not verified (and one timeout).
  EXPECT_NE(md.find("| slsqp | 5 | 0/5 (0 %) | 20 % | 4 | 0 | 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| sqp | 5 | 5/5 (100 %) | 100 % | 0 | 0 | 0 |"), std::string::npos);
  // The nobalance twin leaves the support at its three knots.
  EXPECT_NE(md.find("0 with the balance constraint, 3 without (20, 21, 22)"), std::string::npos);

  // Exports: the performance profile and the per-backend summary.
  const tb::CsvTable prof = tb::read_csv((dir / "performance_profile.csv").string());
  ASSERT_EQ(prof.header, (std::vector<std::string>{"tau", "ipopt", "sqp", "slsqp"}));
  ASSERT_GE(prof.rows.size(), 3u);
  double last_ipopt = -1;
  for (const auto& r : prof.rows) {
    const double ipopt = std::stod(r[1]);
    EXPECT_GE(ipopt, last_ipopt);  // rho is non-decreasing in tau
    last_ipopt = ipopt;
    EXPECT_EQ(std::stod(r[2]), 1.0);  // sqp is the fastest on every problem of the fixture
    EXPECT_EQ(std::stod(r[3]), 0.0);  // slsqp solves none (verified)
  }
  EXPECT_EQ(std::stod(prof.rows.front()[0]), 1.0);
  EXPECT_EQ(std::stod(prof.rows.back()[1]), 1.0);
  const tb::CsvTable sum = tb::read_csv((dir / "backend_summary.csv").string());
  ASSERT_EQ(sum.rows.size(), 3u);
  EXPECT_EQ(sum.rows[1][0], "sqp");
  EXPECT_NEAR(std::stod(sum.rows[1][sum.column("sgm_cpu_normalised")]), 1.0, 1e-12);
  EXPECT_NEAR(std::stod(sum.rows[1][sum.column("sgm_wall_normalised")]), 1.0, 1e-12);
  // ipopt over sqp in CPU time: the SGMs over the four problems all three ran (0.99 x the fixture's wall times).
  EXPECT_NEAR(std::stod(sum.rows[0][sum.column("sgm_cpu_normalised")]), 2.2767, 1e-3);
  // Profiles by iterations and evaluations, which no load changes: the fixture's ipopt takes 40 iterations where
  // sqp takes 25, so ipopt's rho reaches 1 at tau = 1.6; by evaluations (f + grad + c + J + H) 208 / 133.
  const tb::CsvTable by_it = tb::read_csv((dir / "performance_profile_iterations.csv").string());
  ASSERT_EQ(by_it.header, prof.header);
  ASSERT_GE(by_it.rows.size(), 2u);
  EXPECT_EQ(std::stod(by_it.rows[0][1]), 0.0);
  EXPECT_EQ(std::stod(by_it.rows[0][2]), 1.0);
  EXPECT_NEAR(std::stod(by_it.rows[1][0]), 1.6, 1e-9);
  EXPECT_EQ(std::stod(by_it.rows[1][1]), 1.0);
  const tb::CsvTable by_ev = tb::read_csv((dir / "performance_profile_evaluations.csv").string());
  ASSERT_GE(by_ev.rows.size(), 2u);
  EXPECT_NEAR(std::stod(by_ev.rows[1][0]), 208.0 / 133.0, 1e-5);
  EXPECT_TRUE(fs::exists(dir / "performance_profile_wall.csv"));

  // `suite --summary` (bench/lib/suite_summary.cpp) aggregates as the report does: the same cells in the same
  // order with the same figures as the report's problem_summary.csv.
  const tb::CsvTable ps = tb::read_csv((dir / "problem_summary.csv").string());
  const std::vector<tb::suite::SummaryCell> cells = tb::suite::summarize(tb::read_csv((dir / "runs.csv").string()));
  ASSERT_EQ(ps.rows.size(), cells.size());
  ASSERT_GE(cells.size(), 10u);
  auto same = [](const std::string& text, double v) {
    const double p = tb::read_number(text);
    return (std::isnan(p) && std::isnan(v)) || std::abs(p - v) <= 1e-9 * std::max(1.0, std::abs(v));
  };
  for (size_t i = 0; i < cells.size(); ++i) {
    const auto& r = ps.rows[i];
    const tb::suite::SummaryCell& c = cells[i];
    SCOPED_TRACE(c.problem + " " + c.solver);
    EXPECT_EQ(r[ps.column("problem")], c.problem);
    EXPECT_EQ(r[ps.column("backend")], c.solver);
    EXPECT_EQ(std::stoi(r[ps.column("runs")]), c.runs);
    EXPECT_EQ(std::stoi(r[ps.column("nlp_solved")]), c.nlp_solved);
    EXPECT_EQ(r[ps.column("solved")] == "1", c.solved);
    for (const auto& [column, value] : {std::pair<const char*, double>{"median_s", c.median_s}, {"min_s", c.min_s},
                                        {"max_s", c.max_s}, {"iterations", c.iterations}, {"x_best", c.x_best},
                                        {"x_ipopt", c.x_ipopt}, {"cpu_median_s", c.cpu_median_s},
                                        {"cpu_min_s", c.cpu_min_s}, {"cpu_max_s", c.cpu_max_s}})
      EXPECT_TRUE(same(r[ps.column(column)], value)) << column << ": " << r[ps.column(column)] << " vs " << value;
  }
  // slsqp's runs are not nlp_solved: no time, no ratio, no nan in the text.
  const std::string text = tb::suite::summary_table(tb::read_csv((dir / "runs.csv").string()));
  EXPECT_EQ(text.find("nan"), std::string::npos) << text;
  EXPECT_NE(text.find("  slsqp            2        0/2          —"), std::string::npos) << text;

  // Newton steps, counted here from the fixture's files: Ipopt's are its iterations, the SQP's the qp_iterations
  // of its finished runs' history rows; SLSQP reports none.
  const tb::CsvTable runs = tb::read_csv((dir / "runs.csv").string());
  const tb::CsvTable hist = tb::read_csv((dir / "history.csv").string());
  std::map<std::string, double> iterations, steps, runs_of, cpu, linalg;
  for (const auto& r : runs.rows) {
    const std::string st = r[runs.column("status")];
    const std::string b = r[runs.column("backend")];
    // a quasi-Newton run of ipopt or sqp is another row of the report (ipopt-qn, sqp-qn); SLSQP is always one
    if (r[runs.column("nlp")] != "all" || (r[runs.column("hessian")] != "exact" && b != "slsqp") ||
        st == "timeout" || st == "crash" || st == "error" || !(tb::read_number(r[runs.column("wall_s")]) > 0))
      continue;
    iterations[b] += tb::read_number(r[runs.column("iterations")]);
    runs_of[b] += 1;
    cpu[b] += tb::read_number(r[runs.column("cpu_s")]);
    linalg[b] += tb::read_number(r[runs.column("t_linalg_s")]);
    if (b == "ipopt") steps[b] += tb::read_number(r[runs.column("iterations")]);
    if (b == "sqp")
      for (const auto& h : hist.rows)
        if (h[hist.column("run_id")] == r[runs.column("run_id")]) steps[b] += tb::read_number(h[hist.column("qp_iterations")]);
  }
  ASSERT_GT(steps["sqp"], iterations["sqp"]) << "the fixture's SQP takes several QP iterations a step";
  const tb::CsvTable ns = tb::read_csv((dir / "newton_steps.csv").string());
  ASSERT_EQ(ns.header, (std::vector<std::string>{"backend", "runs", "iterations", "newton_steps", "cpu_s", "t_linalg_s"}));
  ASSERT_EQ(ns.rows.size(), 3u);
  for (const auto& r : ns.rows) {
    const std::string b = r[0];
    SCOPED_TRACE(b);
    EXPECT_EQ(tb::read_number(r[1]), runs_of[b]);
    EXPECT_EQ(tb::read_number(r[2]), iterations[b]);
    if (b == "slsqp") EXPECT_EQ(r[3], "");
    else EXPECT_EQ(tb::read_number(r[3]), steps[b]);
    EXPECT_NEAR(tb::read_number(r[4]), cpu[b], 1e-9 * cpu[b]);
    EXPECT_NEAR(tb::read_number(r[5]), linalg[b], 1e-9 * linalg[b]);
  }
  // the whole row: CPU per iteration, CPU and linear algebra per Newton step in ms
  char row[240];
  std::snprintf(row, sizeof row, "| sqp | %.0f | %.0f | %.0f | %.3g | %.3g | %.3g | %.3g |", runs_of["sqp"],
                iterations["sqp"], steps["sqp"], steps["sqp"] / iterations["sqp"], cpu["sqp"] / iterations["sqp"] * 1e3,
                cpu["sqp"] / steps["sqp"] * 1e3, linalg["sqp"] / steps["sqp"] * 1e3);
  EXPECT_NE(md.find(row), std::string::npos) << row;
  std::snprintf(row, sizeof row, "| ipopt | %.0f | %.0f | %.0f | 1 |", runs_of["ipopt"], iterations["ipopt"],
                iterations["ipopt"]);
  EXPECT_NE(md.find(row), std::string::npos) << row;
  fs::remove_all(dir);
}

// What the report says about execution, the time-limit charge, lines cut short and an older folder's QP counts, on
// a copy of the fixture where one plan was executed and failed, one succeeded, Ipopt's paper-a2 run has no verified
// measure for its last two iterates, and meta.json has no history_qp_iterations (a folder of before history.csv
// counted every QP).
TEST(Report, SaysWhyNotExecutableHowMuchTheChargeWeighsAndWhereALineEnds) {
  const fs::path dir = fs::temp_directory_path() / ("tb_test_report_says_" + std::to_string(::getpid()));
  const std::string md = render_patched_fixture(dir,
          "def runs(rows):\n"
          "    for r in rows:\n"
          "        if r['nlp'] != 'all': continue\n"
          "        if r['run_id'] == 'paper-a2_ipopt_rk4_exact_default_cold_r1':\n"
          "            r['executable'], r['exec_check'] = '0', 'wheel unloaded (min 0 N)'\n"
          "        if r['run_id'] == 'paper-a2_sqp_rk4_exact_default_cold_r1':\n"
          "            r['executable'] = '1'\n"
          "def history(rows):\n"
          "    mine = [r for r in rows if r['run_id'] == 'paper-a2_ipopt_rk4_exact_default_cold_r1']\n"
          "    for r in mine[-2:]:\n"
          "        r['kkt_primal_inf'] = r['kkt_dual_inf'] = ''\n"
          "edit(f'{d}/runs.csv', runs)\n"
          "edit(f'{d}/history.csv', history)\n"
          "import json\n"
          "meta = json.load(open(f'{d}/meta.json'))\n"
          "del meta['history_qp_iterations']\n"
          "json.dump(meta, open(f'{d}/meta.json', 'w'))\n");
  ASSERT_FALSE(md.empty());
  EXPECT_NE(md.find("| execution: wheel unloaded (min 0 N) |"), std::string::npos);
  // the SQP's Newton steps of an older folder: a lower bound, said so, and not exported as a count
  const std::size_t sqp_row = md.find("\n| sqp | ", md.find("### Iterations and Newton steps"));
  ASSERT_NE(sqp_row, std::string::npos) << md;
  const std::string row = md.substr(sqp_row + 1, md.find('\n', sqp_row + 1) - sqp_row - 1);
  EXPECT_NE(row.find(" | ≥ "), std::string::npos) << row;
  EXPECT_NE(md.find("**This folder was written before `history.csv` counted every QP**"), std::string::npos);
  const tb::CsvTable ns = tb::read_csv((dir / "newton_steps.csv").string());
  for (const auto& r : ns.rows) {
    if (r[0] == "sqp") {
      EXPECT_EQ(r[3], "") << "a lower bound is no count";
    }
    if (r[0] == "ipopt") {
      EXPECT_NE(r[3], "") << "Ipopt's steps are its iterations, whatever the folder's age";
    }
  }
  // The fixture's runs.csv has no plan_consistent values: not measured, not failed.
  EXPECT_NE(md.find("12/17 runs nlp_solved, plan_consistent not measured on 17 (nor success); 1/2 of the plans "
                    "executed are executable."),
            std::string::npos);
  EXPECT_NE(md.find("The time-limit charge weighs heavily in a small set: ipopt 0 of 4 problems charged (not solved), "
                    "sqp 0 of 4 problems charged (not solved), slsqp 4 of 4 problems charged"),
            std::string::npos);
  EXPECT_NE(md.find("Lines that end before their solve did: ipopt: drawn to its iterate "), std::string::npos);
  EXPECT_NE(md.find("its last 2 without a verified measure"), std::string::npos);
  fs::remove_all(dir);
}

// A runs.csv of another version and a --shift out of range: one line naming the file's missing column or the
// flag, a non-zero exit, no report.
TEST(Report, RefusesAForeignRunsCsvAndABadShiftInOneLine) {
  const fs::path dir = fs::temp_directory_path() / ("tb_test_report_bad_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::copy(fs::path(THROWBENCH_SOURCE_DIR) / "tests/fixtures/bad/summary-bad", dir, fs::copy_options::recursive);
  auto render = [&](const std::string& extra) {
    const std::string cmd = std::string(THROWBENCH_SOURCE_DIR) + "/reports/render.sh " + dir.string() + extra +
                            " > " + (dir / "log.txt").string() + " 2>&1";
    const int rc = std::system(cmd.c_str());
    return std::make_pair(rc, read(dir / "log.txt"));
  };
  const auto [rc, log] = render("");
  EXPECT_NE(rc, 0);
  EXPECT_EQ(log, "render: " + (dir / "runs.csv").string() +
                     " has no column run_id (written by another version of throwbench?)\n");
  fs::copy(fs::path(THROWBENCH_SOURCE_DIR) / "tests/fixtures/suite-small/runs.csv", dir / "runs.csv",
           fs::copy_options::overwrite_existing);
  for (const char* shift : {"nan", "-1"}) {
    const auto [rc2, log2] = render(std::string(" --shift ") + shift);
    EXPECT_NE(rc2, 0);
    EXPECT_EQ(log2, std::string("render: --shift: must be a number in [0, 1000] s (got ") + shift + ")\n");
  }
  EXPECT_FALSE(fs::exists(dir / "report.md"));
  fs::remove_all(dir);
}

// The convergence figure of a backend that ran in two settings (a marker each) with a line that has no finite
// point: SLSQP past its budget, drawn in its own figures, which have no dual infeasibility (the paper matrix).
TEST(Report, ConvergenceFigureDrawsALineWithoutFinitePoints) {
  const fs::path dir = fs::temp_directory_path() / ("tb_test_report_conv_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream py(dir / "draw.py");
    py << "import sys, math, numpy as np\n"
          "sys.path.insert(0, sys.argv[1])\n"
          "from tbreport import convergence as conv\n"
          "def s(marker, dual):\n"
          "    it = np.arange(9.0)\n"
          "    return dict(label='slsqp ' + marker, solver='slsqp', nlp='(26)', marker=marker, it=it, cpu=0.1 * (it + 1),\n"
          "                primal=np.exp(-it), dual=dual, verified=False, tol=1e-6, restoration_gaps=0, run=None)\n"
          "series = [s('o', np.full(9, np.nan)), s('s', np.exp(-np.arange(9.0)))]\n"
          "import matplotlib.pyplot as plt\n"
          "drawn = []\n"
          "close = plt.close\n"
          "plt.close = lambda f=None: (drawn.append(f), close(f))\n"
          "conv.figure(series, sys.argv[2], 'two settings, one line without finite points')\n"
          "axes = [f for f in drawn if hasattr(f, 'axes')][-1].axes\n"
          "def line(ax, label):\n"
          "    return [l for l in ax.get_lines() if l.get_label() == label][0]\n"
          "# against iterations: both settings' primal lines finite; the dual line of 'o' drawn, with no finite point\n"
          "for marker in 'os':\n"
          "    assert np.allclose(line(axes[0], 'slsqp ' + marker).get_ydata(), np.exp(-np.arange(9.0))), marker\n"
          "assert np.isnan(line(axes[2], 'slsqp o').get_ydata()).all()\n"
          "assert np.allclose(line(axes[2], 'slsqp s').get_ydata(), np.exp(-np.arange(9.0)))\n"
          "assert line(axes[2], 'slsqp o').get_marker() == 'o' and line(axes[2], 'slsqp s').get_marker() == 's'\n"
          "print('checked')\n";
  }
  const std::string cmd = "MPLBACKEND=Agg /usr/bin/python3 " + (dir / "draw.py").string() + " " +
                          std::string(THROWBENCH_SOURCE_DIR) + "/reports " + (dir / "c.png").string() + " > " +
                          (dir / "draw.log").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << read(dir / "draw.log");
  EXPECT_EQ(read(dir / "draw.log"), "checked\n");
  EXPECT_GT(fs::file_size(dir / "c.png"), 1000u);
  fs::remove_all(dir);
}

// The section "Across goals" on a copy of the fixture where paper-a2 (cold) is also solved at 12.8 m (ipopt 1.0 s,
// sqp 0.25 s) and 12.9 m (sqp 0.5 s; ipopt 2.0 s, not verified): with the fixture's 13.0 m (ipopt 1.287 and 1.386 s,
// sqp 0.5445 and 0.594 s, slsqp not verified) three goals, so a figure, a table and across_goals.csv.
TEST(ReportPatched, ComparesTheSolversAcrossGoals) {
  const fs::path dir = fs::temp_directory_path() / ("tb_test_report_goals_" + std::to_string(::getpid()));
  const std::string md = render_patched_fixture(dir,
          "def runs(rows):\n"
          "    new = []\n"
          "    for goal, backend, cpu, its, ok in [('12.8', 'ipopt', '1.0', '30', '1'), ('12.8', 'sqp', '0.25', '20', '1'),\n"
          "                                        ('12.9', 'ipopt', '2.0', '50', '0'), ('12.9', 'sqp', '0.5', '22', '1')]:\n"
          "        for r in rows:\n"
          "            if r['run_id'] == f'paper-a2_{backend}_rk4_exact_default_cold_r1':\n"
          "                c = dict(r)\n"
          "                c['run_id'] = f'paper-a2+g{goal}_{backend}_rk4_exact_default_cold_r1'\n"
          "                c['goal_m'], c['cpu_s'], c['iterations'] = goal, cpu, its\n"
          "                c['nlp_solved'] = c['success'] = ok\n"
          "                new.append(c)\n"
          "    for r in rows:\n"
          "        # the horizon variants at 12.8 m too: a second scaling group, which needs a figure of its own\n"
          "        if r['base_scenario'] == 'paper-a2' and r['variant'] and r['goal_m'] == '13.0':\n"
          "            c = dict(r)\n"
          "            c['run_id'] = r['run_id'].replace('paper-a2+', 'paper-a2+g12.8+')\n"
          "            c['goal_m'] = '12.8'\n"
          "            new.append(c)\n"
          "        # slsqp timed out at 12.8 m: a goal it attempted\n"
          "        if r['run_id'] == 'paper-a2_slsqp_rk4_qn_default_cold_r1':\n"
          "            c = dict(r)\n"
          "            c['run_id'] = 'paper-a2+g12.8_slsqp_rk4_qn_default_cold_r1'\n"
          "            c['goal_m'], c['status'], c['nlp_solved'], c['success'] = '12.8', 'timeout', '0', '0'\n"
          "            new.append(c)\n"
          "    rows[:0] = new  # first in runs.csv: paper-a2's ipopt run at 12.8 m is the one shown for paper-a2\n"
          "def doubled_torques(rows):\n"
          "    for r in rows:\n"
          "        for k in ('u1', 'u2'):\n"
          "            r[k] = str(2 * float(r[k])) if r[k] else r[k]  # the last knot has no input\n"
          "def no_cold_success(rows):\n"
          "    for r in rows:\n"
          "        if r['warm_start'] == 'cold': r['success'] = '0'\n"
          "edit(f'{d}/runs.csv', runs)\n"
          "# that run at 12.8 m has a trajectory (another goal than paper-a1's 13.0 m), its torques doubled: four\n"
          "# times the stopping effort of the 13.0 m run\n"
          "shutil.copytree(f'{d}/runs/paper-a2_ipopt_rk4_exact_default_cold_r1',\n"
          "                f'{d}/runs/paper-a2+g12.8_ipopt_rk4_exact_default_cold_r1')\n"
          "edit(f'{d}/runs/paper-a2+g12.8_ipopt_rk4_exact_default_cold_r1/trajectory.csv', doubled_torques)\n"
          "# max-range: no cold solve succeeded, the warm ones did up to 13.1 m\n"
          "edit(f'{d}/max_range/paper-a2_ipopt.csv', no_cold_success)\n");
  ASSERT_FALSE(md.empty());
  EXPECT_NE(md.find("## Across goals"), std::string::npos);
  EXPECT_NE(md.find("### paper-a2 (rk4, tol 1e-06, cold) at 3 goals"), std::string::npos) << md;
  EXPECT_NE(md.find("(figures/across_goals_paper-a2_rk4_tol1e-06_cold.png)"), std::string::npos);
  EXPECT_GT(fs::file_size(dir / "figures/across_goals_paper-a2_rk4_tol1e-06_cold.png"), 1000u);
  // ipopt: verified at 12.8 and 13.0 m; over the fastest (sqp) 1.0 / 0.25 = 4 and 1.3365 / 0.56925 = 2.348, so a
  // geometric mean of 3.06; its median CPU over those goals (1.0 + 1.3365) / 2 = 1.168
  EXPECT_NE(md.find("| ipopt | 2/3 | 1.168 | 1–1.337 | 30–40 | 3.06 | 2.35–4.00 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| sqp | 3/3 | 0.5 | 0.25–0.5693 | 20–25 | 1.00 | 1.00–1.00 |"), std::string::npos) << md;
  // slsqp attempted 12.8 m (timed out) and 13.0 m (not verified)
  EXPECT_NE(md.find("| slsqp | 0/2 | — | — | — | — | — |"), std::string::npos) << md;
  // The A1/A2 finding compares the two approaches at one goal: paper-a2's run at paper-a1's 13.0 m (956.5, as
  // A1's in the fixture), not the one shown for paper-a2 (12.8 m, four times that).
  EXPECT_NE(md.find("over the stopping phase (goal 13 m): A1 956.5, A2 956.5 N² m² s"), std::string::npos) << md;
  // max-range: the largest goal is the warm one where no cold solve succeeded, and no saving is a dash, not "—×".
  EXPECT_NE(md.find("| Approach 2, bounds (28) | 13 | 13.1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| wall | — | — |"), std::string::npos) << md;
  EXPECT_EQ(md.find("—×"), std::string::npos);
  // Two scaling groups (the horizon variants at 12.8 and at 13.0 m), two figures.
  for (const char* f : {"scaling_paper-a2_g12.8_rk4_tol1e-06_cold.png", "scaling_paper-a2_g13_rk4_tol1e-06_cold.png"}) {
    EXPECT_NE(md.find(std::string("(figures/") + f + ")"), std::string::npos) << f;
    EXPECT_TRUE(fs::exists(dir / "figures" / f)) << f;
  }
  // Single-goal scenarios (paper-a1, the delta variants) have no section of their own.
  EXPECT_EQ(md.find("### paper-a1 ("), std::string::npos);
  const std::string csv = read(dir / "across_goals.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "scenario,integrator,tol,warm_start,goal_m,backend,cpu_s_median,iterations_median,nlp_solved,cpu_over_fastest");
  EXPECT_NE(csv.find("paper-a2,rk4,1e-06,cold,12.8,ipopt,1,30,1,4\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("paper-a2,rk4,1e-06,cold,12.9,ipopt,2,50,0,nan\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("paper-a2,rk4,1e-06,cold,12.8,slsqp,nan,nan,0,nan\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("paper-a2,rk4,1e-06,cold,12.9,sqp,0.5,22,1,1\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("paper-a2,rk4,1e-06,cold,13,ipopt,1.3365,40,1,2.347826087\n"), std::string::npos) << csv;
  // The time split draws the goal sweep as one bar per backend, its runs' times summed (a run at each goal; the
  // fixture's 13.0 m sqp run: wall 0.55, evaluations 0.2475, linear algebra 0.165 s, copied to 12.8 and 12.9 m),
  // ipopt's unverified run at 12.9 m among them (it finished), slsqp's timed-out one at 12.8 m not.
  const std::string split = read(dir / "time_split.csv");
  EXPECT_EQ(split.substr(0, split.find('\n')), "bar,backend,runs,sweep_goals,t_eval_s,t_linalg_s,t_rest_s,wall_s");
  EXPECT_NE(split.find("\"paper-a2 (goals 12.8–13, rk4, tol 1e-06, cold) sqp\",sqp,3,3,0.7425,0.495,0.4125,1.65\n"),
            std::string::npos) << split;
  EXPECT_NE(split.find("\"paper-a2 (goals 12.8–13, rk4, tol 1e-06, cold) ipopt\",ipopt,3,3,1.755,1.365,0.78,3.9\n"),
            std::string::npos) << split;
  // slsqp's bar holds 1 of the 3 goals (its 12.8 m run timed out)
  EXPECT_NE(split.find("\"paper-a2 (goals 12.8–13, rk4, tol 1e-06, cold) slsqp\",slsqp,1,3,"), std::string::npos) << split;
  // a single-goal problem keeps a bar of its own run
  EXPECT_NE(split.find("\"paper-a1 (goal 13, rk4, tol 1e-06, cold) ipopt\",ipopt,1,,"), std::string::npos) << split;
  // `suite --force` removes every file the renderer wrote (so that none is left stale beside new rows): the
  // fixture's inputs and this test's own files aside, each entry of the folder is in its list.
  const std::vector<std::string>& removed = tb::suite::earlier_suite_files();
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name == "max_range" || name == "patch.py" || name == "render.log") continue;
    EXPECT_NE(std::find(removed.begin(), removed.end(), name), removed.end()) << name << " is not removed by --force";
  }
  fs::remove_all(dir);
}

// The time-limit charge is the one rule of solved and time (a problem solved by at least half its repetitions
// takes their median; only an unsolved one is charged), a count metric of 0 does not break the profiles, and
// max-range's saving is in CPU time where its CSV has it. On a copy of the fixture where sqp's second paper-a2
// repetition is not verified (one of two: still solved), sqp's first torque70 run took 0 iterations, and the
// max-range CSV records CPU time (cold 1.0 s, warm 0.5 s, against wall 1.2 and 0.3 s); and the motion shown is
// at the scenario's own goal (meta.json's scenario_goals) where another goal's run comes first.
TEST(ReportPatched, ChargesOnlyUnsolvedProblemsCountsFromZeroAndSavesInCpuTime) {
  const fs::path dir = fs::temp_directory_path() / ("tb_test_report_rules_" + std::to_string(::getpid()));
  const std::string md = render_patched_fixture(dir,
          "def runs(rows):\n"
          "    for r in rows:\n"
          "        if r['run_id'] == 'paper-a2_sqp_rk4_exact_default_cold_r2':\n"
          "            r['nlp_solved'] = r['success'] = '0'\n"
          "        if r['run_id'] == 'paper-a2-torque70_sqp_rk4_exact_default_cold_r1':\n"
          "            r['iterations'] = '0'\n"
          "def max_range(rows):\n"
          "    for r in rows:\n"
          "        r['cpu_s'] = '1.0' if r['warm_start'] == 'cold' else '0.5'\n"
          "    return list(rows[0].keys())\n"
          "def at_12_8(rows):\n"
          "    new = [dict(r, run_id=r['run_id'].replace('paper-a2_', 'paper-a2+g12.8_'), goal_m='12.8') for r in rows\n"
          "           if r['run_id'] == 'paper-a2_ipopt_rk4_exact_default_cold_r1']\n"
          "    rows[:0] = new\n"
          "edit(f'{d}/runs.csv', runs)\n"
          "edit(f'{d}/max_range/paper-a2_ipopt.csv', max_range)\n"
          "# paper-a2's ipopt run also at 12.8 m, first in runs.csv, with a trajectory; meta.json names 13.0 m its own\n"
          "edit(f'{d}/runs.csv', at_12_8)\n"
          "shutil.copytree(f'{d}/runs/paper-a2_ipopt_rk4_exact_default_cold_r1',\n"
          "                f'{d}/runs/paper-a2+g12.8_ipopt_rk4_exact_default_cold_r1')\n"
          "import json\n"
          "meta = json.load(open(f'{d}/meta.json'))\n"
          "meta['scenario_goals'] = {'paper-a2': 13.0, 'paper-a1': 13.0}\n"
          "json.dump(meta, open(f'{d}/meta.json', 'w'))\n");
  ASSERT_FALSE(md.empty());
  // the motion shown for paper-a2 is its run at the scenario's own goal, not the first in runs.csv
  EXPECT_NE(md.find("Run `paper-a2_ipopt_rk4_exact_default_cold_r1`"), std::string::npos) << md;
  EXPECT_EQ(md.find("Run `paper-a2+g12.8_ipopt"), std::string::npos);
  // sqp stays the best backend: its paper-a2 time is the verified repetition's (0.5445 s), not a median with the
  // time limit in it (which made ipopt the best)
  const std::string summary = read(dir / "backend_summary.csv");
  const size_t row = summary.find("\nsqp,");
  ASSERT_NE(row, std::string::npos) << summary;
  std::vector<std::string> f;
  std::stringstream line(summary.substr(row + 1, summary.find('\n', row + 1) - row - 1));
  for (std::string v; std::getline(line, v, ',');) f.push_back(v);
  ASSERT_GE(f.size(), 9u) << summary;
  EXPECT_EQ(std::stod(f[8]), 1.0) << summary;  // sgm_cpu_normalised
  EXPECT_NE(md.find("| sqp | 5 | 4/5 (80 %) | 80 % | 1 | 0 | 0 |"), std::string::npos) << md;
  // the iteration profile exists with finite ratios (a best of 0 iterations made it divide by zero)
  const std::string it = read(dir / "performance_ratios_iterations.csv");
  EXPECT_FALSE(it.empty());
  EXPECT_EQ(it.find("nan"), std::string::npos) << it;
  // the warm-start saving in CPU time: 1.0 / 0.5 s, not the wall clock's 4x
  EXPECT_NE(md.find("| cpu | 2.00× | 2.00× |"), std::string::npos) << md;
  EXPECT_NE(md.find("paper-a2 ipopt: 2.00×"), std::string::npos) << md;
  fs::remove_all(dir);
}

}  // namespace test_report
