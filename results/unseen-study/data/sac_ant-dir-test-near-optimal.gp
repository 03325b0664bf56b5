set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/unseen-study/data/sac_ant-dir-test-near-optimal.png"
set title "SAC learning curves: ant-dir-test-near-optimal.h5.curve.jsonl"
set xlabel "environment steps per task"
set ylabel "episode return"
set key outside right
set grid
plot "results/unseen-study/data/sac_ant-dir-test-near-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 1 notitle, "results/unseen-study/data/sac_ant-dir-test-near-optimal.dat" index 0 using 1:2 with lines lw 2 lt 1 title "mean of 5 tasks, band min-max"
