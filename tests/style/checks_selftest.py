#!/usr/bin/env python3
"""Self-test of check_function_length.py and check_format.py on made-up sources."""
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import check_function_length  # noqa: E402


def body(lines: int) -> str:
    return "".join(f"  x += {i};\n" for i in range(lines))


class FunctionLength(unittest.TestCase):
    def lengths(self, text: str, limit: int = 80):
        with tempfile.TemporaryDirectory() as d:
            path = pathlib.Path(d) / "a.cpp"
            path.write_text(text)
            return [(line, length) for line, length, _ in check_function_length.long_functions(path, limit)]

    def test_long_function_is_reported_with_its_signature_line(self):
        text = "namespace a {\nnamespace {\n\nint f(int x,\n      int y) {\n" + body(85) + "  return x;\n}\n\n}  // namespace\n}  // namespace a\n"
        self.assertEqual(self.lengths(text), [(4, 87)])

    def test_short_function_and_reasoned_long_function_pass(self):
        text = ("int g() {\n" + body(70) + "}\n\n// Long: one line per field of the ICD table, in its order.\nint h() {\n"
                + body(90) + "}\n")
        self.assertEqual(self.lengths(text), [])
        counted = "// About 95 lines, on purpose: the paper's steps in order.\nint h() {\n" + body(90) + "}\n"
        self.assertEqual(self.lengths(counted), [])
        unrelated = "// Computes h.\nint h() {\n" + body(90) + "}\n"
        self.assertEqual(self.lengths(unrelated), [(2, 91)])

    def test_member_functions_in_a_class_body_count_and_lambdas_stay_inside(self):
        text = ("struct S {\n  void m() {\n    auto l = [&] {\n" + body(50) + "    };\n" + body(40) + "  }\n};\n")
        self.assertEqual(self.lengths(text), [(2, 93)])

    def test_braces_in_comments_strings_and_raw_strings_are_ignored(self):
        text = ('const char* k = R"(\n{ { {\n)";\n// }\nint f() {\n  const char* s = "}";\n  char c = \'{\';\n'
                "  /* } */\n" + body(81) + "}\n")
        self.assertEqual(self.lengths(text), [(5, 85)])


@unittest.skipUnless(os.environ.get("STAFF_CLANG_FORMAT"), "clang-format not configured")
class Format(unittest.TestCase):
    def run_check(self, source: str) -> int:
        with tempfile.TemporaryDirectory() as d:
            top = pathlib.Path(d)
            (top / ".clang-format").write_text("BasedOnStyle: Google\nColumnLimit: 100\n")
            (top / "src").mkdir()
            (top / "src" / "a.cpp").write_text(source)
            return subprocess.run([sys.executable, str(HERE / "check_format.py"), str(top), "--clang-format",
                                   os.environ["STAFF_CLANG_FORMAT"]], stdout=subprocess.DEVNULL).returncode

    def test_formatted_file_passes(self):
        self.assertEqual(self.run_check("int f() { return 1; }\n"), 0)

    def test_unformatted_file_fails(self):
        self.assertEqual(self.run_check("int   f( ) {return 1;}\n"), 1)


if __name__ == "__main__":
    unittest.main()
