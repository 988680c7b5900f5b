"""The command line's parser (cli/parser.py): number lists starting with ``-`` reach
their option."""

from ThreePlanesWorkbench.cli.parser import CommandParser, join_negative_values


def test_only_number_lists_are_joined_to_their_option():
    parser = CommandParser()
    parser.add_argument("--out")
    parser.add_argument("--flag", action="store_true")
    sub = parser.add_subparsers(dest="action").add_parser("move")
    sub.add_argument("--pose")
    argv = ["--out", "-", "--flag", "move", "--pose", "-1,2e-3,-1:0.5;-0.3", "--", "-4"]
    assert join_negative_values(parser, argv) == [
        "--out", "-", "--flag", "move", "--pose=-1,2e-3,-1:0.5;-0.3", "--", "-4"]
    # a value that is not a number list is left for argparse (here: an error of its own)
    assert join_negative_values(parser, ["move", "--pose", "-x"]) == ["move", "--pose", "-x"]
    # an option of the top parser is not known after the subcommand
    assert join_negative_values(parser, ["move", "--out", "-1"]) == ["move", "--out", "-1"]
