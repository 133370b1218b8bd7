"""benchmarks/dispersion.py's section of docs/results.md: written in place of the old one or at
the end, the sections around it kept, also when make compare rewrites its own section."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, 'benchmarks'))
import compare  # noqa: E402
import dispersion  # noqa: E402


def test_the_section_is_replaced_in_place_or_appended(tmp_path):
    doc = tmp_path / 'results.md'
    doc.write_text('# Results\n\n## Summary\n\nsome\n\n## Comparison\n\nold table\n')
    dispersion.replace_section(str(doc), '## Dispersion', ['first', '', '### Failures', 'x'])
    text = doc.read_text()
    assert text.endswith('## Comparison\n\nold table\n\n## Dispersion\n\nfirst\n\n### Failures\nx\n')
    dispersion.replace_section(str(doc), '## Dispersion', ['second'])
    text = doc.read_text()
    assert text.count('## Dispersion') == 1 and 'first' not in text and text.endswith('second\n')
    # make compare rewrites its section and keeps the one after it
    names = ('ndi', 'l1_tuned', 'npfg_tuned')
    res = {f'p_0kt_{n}': {'completed': True, 'lateral_deviation_m': {'max_abs': 1.0, 'rms': 0.5}}
           for n in names}
    compare.write_doc(str(doc), res, {}, {'l1': 10.0, 'npfg': 12.0}, [(n, None, None) for n in names],
                      'none', 60.0,
                      plans={'p': 'p.yaml'}, winds=[('0kt', 0.0, 'none', 180.0)], tuned_given=True)
    text = doc.read_text()
    assert 'old table' not in text and '| p 0kt | 1.0 / 0.50 (1.00) |' in text
    assert text.index('## Comparison') < text.index('## Dispersion') and text.endswith('second\n')
    assert text.startswith('# Results\n\n## Summary\n\nsome\n')
