% Writes the Octave-made .mat fixtures of tests/core/test_mat_log.cpp (run in this directory:
% octave-cli make_octave_fixtures.m). Octave 7 writes MAT5 only (-v6, -v7), chars as UTF-16.
data = [0 1 -1.5; 0.004 2 2.5e-9; 0.008 3 7];
names = {'time', 'tau_fw', 'tau'};
Ts = 0.004;
save('-v7', 'octave_matrix_v7.mat', 'data', 'names', 'Ts');
logged = int16([0 10; 1 11; 2 12]);
cols = ['t       '; 'position'];
save('-v6', 'octave_charnames_v6.mat', 'logged', 'cols');
s.time = [0; 0.5; 1];
s.signals(1).values = [1; 2; 3];
s.signals(1).dimensions = 1;
s.signals(1).label = 'tau_fw';
s.signals(1).blockName = 'model/Controller';
s.signals(2).values = [4 7; 5 8; 6 9];
s.signals(2).dimensions = 2;
s.signals(2).label = '';
s.signals(2).blockName = 'model/Arm/joint q';
s.blockName = 'model/To Workspace';
save('-v7', 'octave_swt_v7.mat', 's');
