"""Installs hetero-suite: the suite, the agents and the launcher."""

import setuptools

setuptools.setup(
    name='hetero-suite',
    version='0.1.0',
    description=('A dm_control benchmark suite for transfer RL across tasks '
                 'with heterogeneous state and action spaces.'),
    packages=setuptools.find_packages(include=['hetero_suite', 'hetero_suite.*',
                                               'configs', 'baselines',
                                               'agents', 'agents.*',
                                               'launch', 'launch.*']),
    package_data={'baselines': ['sources/*.pt', 'sources/*.json',
                               'sources/*/*.pt', 'sources/*/*.json',
                               'scores/*.json', 'scores/*/*.json',
                               'paper_tables.json', 'calibration/*',
                               'claims/*.md', 'claims/*.json',
                               'claims/*/*', 'leaderboard/*',
                               'diagnostics/*/*.json',
                               'diagnostics/*/*/*.json', 'ladder/*.md',
                               'ladder/*/*', 'input_rules/*',
                               'input_rules/*/*.json',
                               'diagnostics/*/*/*.md',
                               'diagnostics/*/*/*/*.json']},
    python_requires='>=3.10',
    install_requires=[
        'dm-control>=1.0.52',
        'mujoco>=4.0.1',
        'numpy',
        'absl-py',
        'ml-collections',
        'lxml',
        'imageio',
        'torch>=2.13.0',
        'scipy',
        'matplotlib',
        'tqdm',
    ],
    extras_require={
        'test': ['pytest==9.2.0', 'ruff==0.17.7', 'shimmy==2.0.1',
                 'gymnasium==1.4.0',
                 'imageio-ffmpeg==0.8.2'],
        'ray': ['ray==2.60.0'],
        'gym': ['shimmy==2.0.1', 'gymnasium==1.4.0'],
    },
)
