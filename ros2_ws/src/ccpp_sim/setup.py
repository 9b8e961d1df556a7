from glob import glob

from setuptools import find_packages, setup

package_name = 'ccpp_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/worlds', glob('worlds/*')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ccpp maintainers',
    maintainer_email='ccpp@example.com',
    description='Kinematic simulator, bag recording and playback of ccpp.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'sim_node = ccpp_sim.sim_node:main',
            'ccpp-record = ccpp_sim.record:main',
            'ccpp-play = ccpp_sim.play:main',
            'ccpp-demo = ccpp_sim.demo:main',
            'ccpp-soak = ccpp_sim.soak:main',
            'ccpp-playback-soak = ccpp_sim.playback_soak:main',
            'ccpp-closed-loop-bench = ccpp_sim.closed_loop_bench:main',
            'ccpp-fuzz-bench = ccpp_sim.fuzz_bench:main',
        ],
    },
)
