"""Generated sections of the result documents (docs/results.md): make compare's and make
dispersion's."""
import os


def replace_section(path, heading, body, title=None):
    """Write ``body`` (lines) as the section ``heading`` of the markdown file ``path``: in place of
    the section there is (up to the next heading of its level), else at the end (of ``title``,
    the first line of a file that does not exist yet).  The sections around it stay."""
    text = '' if title is None else title + '\n'
    if os.path.exists(path):
        with open(path) as f:
            text = f.read()
    block = '\n'.join([heading, ''] + body).rstrip('\n') + '\n'
    marker = f'\n{heading}\n'
    if marker in text:
        i = text.index(marker) + 1
        j = text.find('\n## ', i)
        text = text[:i] + block + (text[j:] if j >= 0 else '')
    else:
        text = text.rstrip('\n') + '\n\n' + block
    with open(path, 'w') as f:
        f.write(text)
