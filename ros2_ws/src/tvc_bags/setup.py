from glob import glob

from setuptools import find_packages, setup

package_name = 'tvc_bags'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='TVC platform maintainers',
    maintainer_email='maintainers@tvc-platform.org',
    description='MCAP recording and replay in the rosbag2 format, reports and replay evaluation for the TVC platform.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'record = tvc_bags.recorder_node:main',
            'play = tvc_bags.player_node:main',
            'report = tvc_bags.report:main',
            'reindex = tvc_bags.reindex:main',
            'info = tvc_bags.info:main',
        ],
    },
)
