"""The paper's companion: what serves the book of Mozelli and Campos' paper, not the library.

examples   the models of the paper's numerical examples, the book's plants (an inverted
           pendulum, a double well) and the random populations of chapter 9
readings   readings of a printed local design: which variant of Theorem 3 produced it
study      the random-model study: how often the derivative term helps (chapter 9)
verdicts   the verdict words of the book's claims, from their evidence

Nothing in :mod:`tsfuzzy` imports this subpackage; it imports the library. Import its
modules by name (``from tsfuzzy.paper import examples``).
"""
