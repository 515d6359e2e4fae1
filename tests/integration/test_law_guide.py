#!/usr/bin/python3
"""The law guide's commands run as written: every command in the code blocks of the README's
"Your control law" section and of laws/README.md, read out of the files and run one by one from
the repository's root, with HOME a fresh folder (the README installs into ~/ehs_hil and builds
the law in ~/my_law) and EDITOR a program that changes nothing. Each must exit 0; what they
leave is then checked: the law built outside the tree ran in lock-step, law_check passed, the
scorecards are complete."""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

GUIDE_RUNS = os.path.join(rig.ROOT, "runs", "law_guide")  # where laws/README.md's commands write


def code_blocks(path, section=None):
    """The lines of the ``` blocks of a Markdown file (of one '## ' section, if given)."""
    with open(path) as f:
        text = f.read()
    if section is not None:
        start = text.index(f"## {section}\n")
        end = text.find("\n## ", start + 1)
        text = text[start:end if end >= 0 else len(text)]
    lines = []
    for block in re.findall(r"^```\n(.*?)^```", text, re.S | re.M):
        lines += [line for line in block.splitlines() if line.strip()]
    return lines


class LawGuide(unittest.TestCase):
    def setUp(self):
        self.home = tempfile.TemporaryDirectory(prefix="hil_guide_")
        shutil.rmtree(GUIDE_RUNS, ignore_errors=True)

    def tearDown(self):
        self.home.cleanup()
        shutil.rmtree(GUIDE_RUNS, ignore_errors=True)

    def run_as_written(self, line):
        env = dict(os.environ, HOME=self.home.name, EDITOR="true")
        r = subprocess.run(["bash", "-c", line], cwd=rig.ROOT, env=env, capture_output=True,
                           text=True, timeout=600)
        self.assertEqual(r.returncode, 0, f"{line}\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
        return r

    def test_every_command_of_the_law_guide_runs_as_written(self):
        readme = code_blocks(os.path.join(rig.ROOT, "README.md"), "Your control law")
        laws = code_blocks(os.path.join(rig.ROOT, "laws", "README.md"))
        self.assertEqual(len(readme), 7, readme)
        self.assertEqual(len(laws), 6, laws)
        out = {}
        for line in readme + laws:
            out[line] = self.run_as_written(line)
        home = self.home.name
        # The README's law, built outside the tree against the installed package, ran on
        # backstepping_table5's experiment (whose file names its law by the older spelling).
        s = rig.load_json(os.path.join(home, "my_law", "run", "summary.json"))
        self.assertTrue(s["complete"])
        self.assertEqual(s["mode"], "lockstep")
        law = rig.load_json(os.path.join(home, "my_law", "run", "controller_summary.json"))["law"]
        self.assertEqual(law["name"], "sliding_mode")
        # Measured 0.0018 mm (lock-step, seed 42, the paper's sine); bound 0.003 mm.
        self.assertLess(s["tracking"]["steady_rms_error_m"] * 1e3, 0.003)
        check = next(r.stdout for line, r in out.items() if "law_check" in line and "my_law" in line)
        self.assertIn("allocations in the loop: 0", check)
        self.assertIn("the law keeps the contract", check)
        card = rig.load_json(os.path.join(home, "my_law", "scorecard", "scorecard.json"))
        self.assertEqual(card["failed"], [])
        self.assertTrue(os.path.exists(os.path.join(home, "my_law", "scorecard", "bode.png")))
        # laws/README.md: the law_check test of the law's own project ran and passed.
        ctest = next(r.stdout for line, r in out.items() if "ctest" in line)
        self.assertIn("sliding_mode_law_check", ctest)
        self.assertIn("100% tests passed", ctest)


if __name__ == "__main__":
    rig.main()
