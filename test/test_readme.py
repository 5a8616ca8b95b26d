"""The README states what CI runs and documents every parameter and topic."""
import os
import re

from lamost_mount.readme_tables import render

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def read(name):
    with open(os.path.join(REPO, name), encoding='utf-8') as fh:
        return fh.read()


def test_ci_runs_the_readme_test_command():
    readme = read('README.md')
    m = re.search(r'<!-- test-command -->\n```(?:sh|bash)?\n(.+?)\n```', readme)
    assert m, 'README must hold the test command after <!-- test-command -->'
    ci = read('.ci/run')
    assert f"TEST_COMMAND='{m.group(1)}'" in ci


def test_tables_are_current():
    readme = read('README.md')
    assert render(readme) == readme, 'run: python -m lamost_mount.readme_tables README.md'
    # the generated blocks are there, not empty
    assert '| `rate_hz` | /** |' in readme and '| `/mount/encoder` |' in readme
