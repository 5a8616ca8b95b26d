"""The README states what CI runs; the docs' parameter and topic tables are current."""
import os
import re

from lamost_mount.tools.doc_tables import default_config, render

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def read(name):
    with open(os.path.join(REPO, name), encoding='utf-8') as fh:
        return fh.read()


def test_ci_runs_the_readme_test_command():
    readme = read('README.md')
    m = re.search(r'<!-- test-command -->\n```(?:sh|bash)?\n(.+?)\n```', readme)
    assert m, 'README must hold the test command after <!-- test-command -->'
    ci = read('.ci/run')
    assert f"TEST_COMMAND='{m.group(1)}'" in ci


def test_the_two_set_up_commands_come_first():
    blocks = re.findall(r'```(?:sh|bash)?\n(.+?)\n```', read('README.md'), flags=re.S)
    assert 'lamost-mount-launch --reference both' in blocks[0]
    assert 'python -m pytest' in blocks[1]


def test_tables_are_current():
    params, topics = read('docs/parameters.md'), read('docs/topics.md')
    msg = ('run: python -m lamost_mount.tools.doc_tables docs/parameters.md docs/topics.md '
           'config/default.yaml')
    assert render(params) == params and render(topics) == topics, msg
    assert read('config/default.yaml') == default_config(), msg
    # the generated blocks are there, not empty
    assert '| `rate_hz` | /** |' in params and '| `/mount/encoder` |' in topics


def test_readme_is_short():
    assert len(read('README.md').splitlines()) <= 150
