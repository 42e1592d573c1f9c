"""τ of docs/semantics.md is written twice on purpose (the checker shares no code with the encoder):
once for the encoder's margins, once for the checker's comparisons. They must agree."""

from itmp_cli.check import trace
from itmp_cli.model import formula


def test_encoder_and_checker_use_the_same_tau() -> None:
    assert formula.TOLERANCE == trace.TOLERANCE == 0.01
    assert formula.MARGIN > trace.TOLERANCE  # strict relations stay clear of the checker's slack
