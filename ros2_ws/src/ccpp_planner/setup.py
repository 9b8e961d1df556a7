from glob import glob

from setuptools import find_packages, setup

package_name = 'ccpp_planner'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/models', glob('models/*')),
        ('share/' + package_name + '/scenarios', glob('scenarios/*.yaml')),
        ('share/' + package_name + '/maps/basement', glob('maps/basement/*')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ccpp maintainers',
    maintainer_email='ccpp@example.com',
    description='Coverage planner of ccpp: the planner node, its runtime, game and policies.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'planner_node = ccpp_planner.planner_node:main',
        ],
    },
)
