#!/usr/bin/env python3
"""scripts/long-functions.py: its brace scanner on cases with known answers,
(initialiser-list braces, lambdas, braces in comments and literals, raw
strings, extern "C", a braced default argument), and its --check on a tree with one unmarked long function, one marked one
and one stale mark (so the rule's test can fail).

usage: test_long_functions.py SOURCE_DIR
"""
import importlib.util
import pathlib
import subprocess
import sys
import tempfile

source = pathlib.Path(sys.argv[1])
script = source / "scripts/long-functions.py"
spec = importlib.util.spec_from_file_location("long_functions", script)
lf = importlib.util.module_from_spec(spec)
spec.loader.exec_module(lf)
failures = []


def expect(what, got, want):
    if got != want:
        failures.append(f"{what}: got {got!r}, expected {want!r}")


# Each function's (name, first line, last line), counted by hand.
CASE = r'''#include <string>
#define BRACES(x) { x }
namespace a::b {
namespace {
int f(int x) {        // line 5
  const char* s = "}}}";
  char c = '{';
  /* } */
  auto l = [](int y) { return y; };
  return l(x) + 1'000;
}                     // line 11
constexpr int kTable[] = {1, 2, 3};
enum class E { A, B };
}  // namespace
class C : public D {
 public:
  C(int v) : v_{v}, w_(v) {   // line 17
    std::string r = R"x(no } here)x";
  }                           // line 19
  int get() const { return v_; }  // line 20
  struct Inner {
    void g() noexcept {       // line 22
    }
  };
 private:
  int v_, w_;
};
template <class T>
auto h(T t) -> decltype(t + 1) {  // line 29
  if (t) {
    return t;
  }
  return t + 1;
}                                 // line 34
bool C::operator==(const C& o) const {  // line 35
  return v_ == o.v_;
}
extern "C" {
void cfun(void) {}                // line 39
}
std::vector<double> chi2_of(const W& w = {},
                            int* done = nullptr) {  // line 42
  return {};
}                                 // line 44
}  // namespace a::b
'''
with tempfile.TemporaryDirectory() as d:
    p = pathlib.Path(d) / "case.cpp"
    p.write_text(CASE)
    _, found = lf.functions_of(p)
    expect("functions found", found,
           [("f", 5, 11), ("C", 17, 19), ("get", 20, 20), ("g", 22, 23), ("h", 29, 34),
            ("C::operator==", 35, 37), ("cfun", 39, 39),
            ("chi2_of", 41, 44)])

# --check over a tree: src/ with a long function lacking a reason fails, with
# its reason passes, a stale reason fails.
body = "\n".join(f"  x += {i};" for i in range(90))
long_fn = "int long_one(int x) {\n" + body + "\n  return x;\n}\n"


def check(text):
    with tempfile.TemporaryDirectory() as d:
        (pathlib.Path(d) / "src").mkdir()
        (pathlib.Path(d) / "include").mkdir()
        (pathlib.Path(d) / "src/a.cpp").write_text(text)
        r = subprocess.run([sys.executable, str(script), "--check", d], capture_output=True,
                           text=True)
        return r.returncode, r.stdout


code, out = check(long_fn)
expect("unmarked long function: exit code", code, 1)
expect("unmarked long function: listed", "93  src/a.cpp:1  long_one  NO REASON" in out, True)
code, out = check("// One step.\n// Long function: a linear sequence of steps.\n" + long_fn)
expect("marked long function: exit code", code, 0)
code, out = check("// Long function: no longer.\nint f() {\n  return 1;\n}\n")
expect("stale reason: exit code", code, 1)

if failures:
    print("\n".join(failures))
    sys.exit(1)
print("long-functions.py: scanner and check as expected")
