"""Placeholder."""


def main():
    print('sim_demo')
