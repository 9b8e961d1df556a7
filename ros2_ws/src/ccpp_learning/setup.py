from setuptools import find_packages, setup

package_name = 'ccpp_learning'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    package_data={'ccpp_learning.game_web': ['static/*']},
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ccpp maintainers',
    maintainer_email='ccpp@example.com',
    description='Learning and benchmarking for ccpp: training, DAgger, evaluation and ccpp-bench.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'ccpp-bench = ccpp_learning.bench:main',
            'ccpp-game = ccpp_learning.game_web.cli:main',
            'ccpp-game-speed = ccpp_learning.game_speed:main',
            'ccpp-train = ccpp_learning.train:main',
            'ccpp-train-scale = ccpp_learning.scale_dagger:main',
            'ccpp-train-ties = ccpp_learning.tie_cem:main',
            'ccpp-finetune-scale = ccpp_learning.scale_rl:main',
            'ccpp-policy-latency = ccpp_learning.policy_latency:main',
        ],
    },
)
