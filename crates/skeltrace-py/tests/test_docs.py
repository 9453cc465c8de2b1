"""The examples in the package's docstrings run and print what they show."""

import doctest

import skeltrace


def test01_docstring_examples_hold():
    # Not recursive: the module's functions are listed, each once.
    finder = doctest.DocTestFinder(recurse=False, exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    objects = [skeltrace] + [getattr(skeltrace, name) for name in skeltrace.__all__]
    examples = 0
    for obj in objects:
        for test in finder.find(obj, getattr(obj, "__name__", "skeltrace"), module=False):
            examples += len(test.examples)
            runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, result
    # Every public function shows an example.
    assert examples >= 8, examples
